#!/usr/bin/python3
"""A client of the isodex gRPC service in another language: Debian's
python3-grpcio and python3-protobuf, with stubs generated at test time from
proto/isodex/v1/isodex.proto (protoc + grpc_python_plugin) into the build
tree. Starts `isodex serve` on a copy of the fixture store and calls every
RPC, the health service and server reflection. With --pg-uri-file, the
server's store is a fresh schema of the test PostgreSQL cluster instead,
filled by `isodex index` from the fixture's models.

Usage: grpc_client_test.py --isodex BIN --fixture DIR --proto-dir DIR
                           --grpc-proto-dir DIR --out DIR [--pg-uri-file FILE]
"""
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import unittest

ARGS = None
FAST = ["--target-points", "400", "--pairing-samples", "150", "--seed", "7"]


def generate_stubs(out):
    gen = os.path.join(out, "gen")
    shutil.rmtree(gen, ignore_errors=True)
    os.makedirs(gen)
    plugin = shutil.which("grpc_python_plugin") or "/usr/bin/grpc_python_plugin"
    for root, proto in [(ARGS.proto_dir, "isodex/v1/isodex.proto"),
                        (ARGS.grpc_proto_dir, "grpc/health/v1/health.proto"),
                        (ARGS.grpc_proto_dir, "grpc/reflection/v1alpha/reflection.proto")]:
        subprocess.run(["protoc", "-I", root, "--python_out", gen, "--grpc_out", gen,
                        "--plugin=protoc-gen-grpc=" + plugin, os.path.join(root, proto)],
                       check=True)
    # Packages for the generated modules (protoc does not write them); gen/grpc
    # is not one: its subpackages are grafted onto the real grpc package.
    for dirpath, _, _ in os.walk(gen):
        if dirpath not in (gen, os.path.join(gen, "grpc")):
            open(os.path.join(dirpath, "__init__.py"), "a").close()
    sys.path.insert(0, gen)
    import grpc
    grpc.__path__.append(os.path.join(gen, "grpc"))


def wait_until(condition, timeout_s, poll_s=0.02):
    """Calls condition() until it is true (True) or timeout_s has passed
    (False), polling every poll_s seconds (tests/util/wait.h's WaitUntil)."""
    deadline = time.monotonic() + timeout_s
    while True:
        if condition():
            return True
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        time.sleep(min(poll_s, left))


class Server:
    """`isodex serve` on 127.0.0.1 with a free port."""

    def __init__(self, db, out, extra=()):
        port_file = os.path.join(out, "port")
        if os.path.exists(port_file):
            os.remove(port_file)
        self.log_path = os.path.join(out, "server.log")
        self.proc = subprocess.Popen(
            [ARGS.isodex, "serve", "--db", db, "--listen", "127.0.0.1:0",
             "--port-file", port_file] + FAST + list(extra),
            stdout=subprocess.DEVNULL, stderr=open(self.log_path, "w"))
        def serving_or_exited():
            if self.proc.poll() is not None:
                return True
            return os.path.exists(port_file) and open(port_file).read().endswith("\n")

        if not wait_until(serving_or_exited, timeout_s=60):
            raise RuntimeError("server did not start")
        if self.proc.poll() is not None:
            raise RuntimeError("server exited: " + open(self.log_path).read())
        self.port = int(open(port_file).read())

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(timeout=30)


def sqlite_store():
    """The server's own store: a copy of the fixture's, made the
    CLI-independent way (sqlite's backup through Python's sqlite3 module)."""
    import sqlite3
    db = os.path.join(ARGS.out, "store.db")
    for suffix in ("", "-wal", "-shm"):
        if os.path.exists(db + suffix):
            os.remove(db + suffix)
    src = sqlite3.connect("file:" + os.path.join(ARGS.fixture, "store.db") + "?mode=ro",
                          uri=True)
    dst = sqlite3.connect(db)
    src.backup(dst)
    dst.close()
    src.close()
    return db


def pg_store():
    """A fresh schema of the test cluster holding the fixture's models,
    indexed as the fixture store was (tests/grpc_store.sh)."""
    with open(ARGS.pg_uri_file) as f:
        base = f.read().strip()
    schema = "py_%d" % os.getpid()
    subprocess.run(["psql", "-q", base, "-c", "DROP SCHEMA IF EXISTS %s CASCADE" % schema,
                    "-c", "CREATE SCHEMA %s" % schema], check=True)
    db = base + "&options=-csearch_path%3D" + schema
    replica_file = os.path.join(os.path.dirname(ARGS.pg_uri_file), "replica_uri")
    with open(replica_file) as f:
        PythonClientTest.replica_db = f.read().strip() + "&options=-csearch_path%3D" + schema
    subprocess.run([ARGS.isodex, "index", os.path.join(ARGS.fixture, "models"), "--db", db,
                    "-j", "2"] + FAST, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return db


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import grpc
        from isodex.v1 import isodex_pb2, isodex_pb2_grpc
        from grpc.health.v1 import health_pb2, health_pb2_grpc
        from grpc.reflection.v1alpha import reflection_pb2, reflection_pb2_grpc
        cls.grpc = grpc
        cls.pb = isodex_pb2
        cls.health_pb2 = health_pb2
        cls.reflection_pb2 = reflection_pb2
        if ARGS.pg_uri_file:
            cls.db = pg_store()
        else:
            cls.db = sqlite_store()
        cls.server = Server(cls.db, ARGS.out, extra=["--refresh", "0.2"])
        cls.channel = grpc.insecure_channel("127.0.0.1:%d" % cls.server.port)
        cls.stub = isodex_pb2_grpc.IsodexStub(cls.channel)
        cls.health = health_pb2_grpc.HealthStub(cls.channel)
        cls.reflection = reflection_pb2_grpc.ServerReflectionStub(cls.channel)

    @classmethod
    def tearDownClass(cls):
        cls.channel.close()
        code = cls.server.stop()
        assert code == 0, "server exit code %d" % code

    def cli(self, *args):
        r = subprocess.run([ARGS.isodex] + list(args), capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        return r.stdout

    def test_health_and_reflection(self):
        r = self.health.Check(self.health_pb2.HealthCheckRequest(service=""), timeout=10)
        self.assertEqual(r.status, self.health_pb2.HealthCheckResponse.SERVING)
        r = self.health.Check(self.health_pb2.HealthCheckRequest(service="isodex.v1.Isodex"),
                              timeout=10)
        self.assertEqual(r.status, self.health_pb2.HealthCheckResponse.SERVING)
        req = self.reflection_pb2.ServerReflectionRequest(list_services="")
        services = set()
        for resp in self.reflection.ServerReflectionInfo(iter([req]), timeout=10):
            services.update(s.name for s in resp.list_services_response.service)
        self.assertIn("isodex.v1.Isodex", services)
        self.assertIn("grpc.health.v1.Health", services)
        # The service's schema is discoverable: the file that defines it.
        req = self.reflection_pb2.ServerReflectionRequest(file_containing_symbol="isodex.v1.Isodex")
        files = [r.file_descriptor_response for r in
                 self.reflection.ServerReflectionInfo(iter([req]), timeout=10)]
        self.assertTrue(files and files[0].file_descriptor_proto)

    def test_every_rpc(self):
        pb = self.pb
        # GetPart equals `isodex parts --json` for that part.
        part = self.stub.GetPart(pb.GetPartRequest(part_id="plate-with-hole"), timeout=10)
        local = json.loads(self.cli("parts", "--db", self.db, "--json"))
        mine = [p for p in local["parts"] if p["part_id"] == "plate-with-hole"][0]
        self.assertEqual(part.face_count, mine["faces"])
        self.assertEqual(part.sha256, mine["sha256"])
        self.assertEqual(part.symmetry_count, mine["symmetries"])
        self.assertEqual(part.status, pb.PART_STATUS_INDEXED)

        # ListParts through every page equals the CLI's list.
        ids, token, pages = [], "", 0
        while True:
            page = self.stub.ListParts(pb.ListPartsRequest(page_size=2, page_token=token),
                                       timeout=10)
            ids += [p.part_id for p in page.parts]
            pages += 1
            token = page.next_page_token
            if not token:
                break
        self.assertEqual(ids, [p["part_id"] for p in local["parts"]])
        self.assertEqual(page.total_count, len(ids))
        failed = self.stub.ListParts(pb.ListPartsRequest(status_filter=pb.PART_STATUS_FAILED),
                                     timeout=10)
        self.assertEqual([p.part_id for p in failed.parts], ["garbage"])

        # GetSymmetries equals `isodex show --json`.
        sym = self.stub.GetSymmetries(pb.GetSymmetriesRequest(part_id="freeform-c4"), timeout=10)
        shown = json.loads(self.cli("show", "freeform-c4", "--db", self.db, "--json"))
        self.assertEqual(len(sym.detection.symmetries), len(shown["symmetries"]))
        for s, j in zip(sym.detection.symmetries, shown["symmetries"]):
            cls = pb.IsometryClass.Name(getattr(s.params, "class"))
            self.assertEqual(cls, "ISOMETRY_CLASS_" + j["class"].upper())
            self.assertEqual(list(s.patch_a.faces), j["patch_a"]["faces"])
            self.assertEqual(list(s.patch_b.faces), j["patch_b"]["faces"])
            self.assertEqual(s.support, j["support"])
            self.assertAlmostEqual(s.rms_deviation, j["rms_deviation"], places=12)
            self.assertAlmostEqual(s.coverage, j["coverage"], places=12)
            m = list(s.transform.row_major_3x4)
            self.assertEqual(m, [v for row in j["matrix"] for v in row])
        self.assertEqual([g.type for g in sym.detection.groups],
                         [g["type"] for g in shown["groups"]])
        self.assertEqual(sym.model.area, shown["model"]["area"])

        # FindSimilarParts: the identical copy ranks first.
        sim = self.stub.FindSimilarParts(
            pb.FindSimilarPartsRequest(part_id="freeform-c4", top_k=3), timeout=60)
        self.assertGreater(len(sim.results), 0)
        self.assertEqual(sim.results[0].part_id, "freeform-c4-copy")
        self.assertEqual(sim.results[0].rank, 1)
        self.assertGreater(sim.results[0].score, 0.9)

        # IndexPart streamed in small chunks, then unchanged, then deleted.
        with open(os.path.join(ARGS.fixture, "models", "torus.brep"), "rb") as f:
            data = f.read()
        def chunks():
            step = 4096
            for i in range(0, len(data), step):
                if i == 0:
                    yield pb.IndexPartChunk(part_id="py/torus", format=pb.MODEL_FORMAT_BREP,
                                            data=data[i:i + step])
                else:
                    yield pb.IndexPartChunk(data=data[i:i + step])
        r = self.stub.IndexPart(chunks(), timeout=120)
        self.assertEqual(r.outcome, pb.INDEX_OUTCOME_INDEXED)
        self.assertEqual(r.part.part_id, "py/torus")
        torus = self.stub.GetPart(pb.GetPartRequest(part_id="torus"), timeout=10)
        self.assertEqual(r.part.sha256, torus.sha256)
        r = self.stub.IndexPart(chunks(), timeout=120)
        self.assertEqual(r.outcome, pb.INDEX_OUTCOME_UNCHANGED)
        self.stub.DeletePart(pb.DeletePartRequest(part_id="py/torus"), timeout=10)
        with self.assertRaises(self.grpc.RpcError) as e:
            self.stub.GetPart(pb.GetPartRequest(part_id="py/torus"), timeout=10)
        self.assertEqual(e.exception.code(), self.grpc.StatusCode.NOT_FOUND)

    def test_errors(self):
        pb, grpc = self.pb, self.grpc
        cases = [
            (lambda: self.stub.GetSymmetries(pb.GetSymmetriesRequest(part_id=""), timeout=10),
             grpc.StatusCode.INVALID_ARGUMENT, "part_id"),
            (lambda: self.stub.GetSymmetries(pb.GetSymmetriesRequest(part_id="nope"), timeout=10),
             grpc.StatusCode.NOT_FOUND, "nope"),
            (lambda: self.stub.FindSimilarParts(
                pb.FindSimilarPartsRequest(part_id="torus", face_ids=[10000]), timeout=10),
             grpc.StatusCode.INVALID_ARGUMENT, "face_ids"),
            (lambda: self.stub.FindSimilarParts(pb.FindSimilarPartsRequest(), timeout=10),
             grpc.StatusCode.INVALID_ARGUMENT, "query"),
            (lambda: self.stub.IndexPart(iter([pb.IndexPartChunk(part_id="x", data=b"junk")]),
                                         timeout=30),
             grpc.StatusCode.INVALID_ARGUMENT, "data"),
        ]
        for call, code, text in cases:
            with self.assertRaises(grpc.RpcError) as e:
                call()
            self.assertEqual(e.exception.code(), code, e.exception.details())
            self.assertIn(text, e.exception.details())

    def test_other_writers_part_is_ranked_within_the_refresh_bound(self):
        # Another process (an indexer) stores a copy of freeform-c4; the
        # server polls the store every --refresh 0.2 s and rebuilds its
        # snapshot: the copy is ranked within the refresh plus one rebuild.
        pb = self.pb
        late = os.path.join(ARGS.out, "late")
        shutil.rmtree(late, ignore_errors=True)
        os.makedirs(late)
        shutil.copy(os.path.join(ARGS.fixture, "models", "freeform-c4.brep"),
                    os.path.join(late, "freeform-c4-late.brep"))
        self.cli("index", late, "--db", self.db, "-j", "1", *FAST)
        def ranked():
            sim = self.stub.FindSimilarParts(
                pb.FindSimilarPartsRequest(part_id="freeform-c4", top_k=5), timeout=60)
            return "freeform-c4-late" in [r.part_id for r in sim.results]
        start = time.monotonic()
        self.assertTrue(wait_until(ranked, timeout_s=60, poll_s=0.05),
                        "the other writer's part was not ranked within 60 s")
        print("ranked %.2f s after the indexer ended" % (time.monotonic() - start),
              file=sys.stderr)
        self.stub.DeletePart(pb.DeletePartRequest(part_id="freeform-c4-late"), timeout=10)


# Several servers on one store (issue 17): run on PostgreSQL. On a SQLite
# file this currently fails after another process has written the file
# while the server ran (the server's reads then end in SQLITE_IOERR_SHORT_READ,
# code 522; the same with the build before PostgreSQL support), so the
# SQLite run leaves it out until that is fixed.
def second_server_ranks_the_first_ones_upload(self):
    # Two servers share one store: an upload to this one is ranked by
    # the other within its refresh plus one rebuild.
    import grpc
    from isodex.v1 import isodex_pb2_grpc
    pb = self.pb
    out = os.path.join(ARGS.out, "second")
    os.makedirs(out, exist_ok=True)
    second = Server(self.db, out, extra=["--refresh", "0.2"])
    channel = grpc.insecure_channel("127.0.0.1:%d" % second.port)
    try:
        other = isodex_pb2_grpc.IsodexStub(channel)
        with open(os.path.join(ARGS.fixture, "models", "freeform-c4.brep"), "rb") as f:
            data = f.read()
        r = self.stub.IndexPart(iter([pb.IndexPartChunk(
            part_id="py/uploaded-c4", format=pb.MODEL_FORMAT_BREP, data=data)]), timeout=120)
        self.assertEqual(r.outcome, pb.INDEX_OUTCOME_INDEXED)
        def ranked():
            sim = other.FindSimilarParts(
                pb.FindSimilarPartsRequest(part_id="freeform-c4", top_k=5), timeout=60)
            return "py/uploaded-c4" in [x.part_id for x in sim.results]
        self.assertTrue(wait_until(ranked, timeout_s=60, poll_s=0.05),
                        "the second server did not rank the upload within 60 s")
        self.stub.DeletePart(pb.DeletePartRequest(part_id="py/uploaded-c4"), timeout=10)
    finally:
        channel.close()
        self.assertEqual(second.stop(), 0)


# A server reading a hot standby (--read-db) and writing the primary.
def replica_serves_the_queries_and_uploads_go_to_the_primary(self):
    import grpc
    from isodex.v1 import isodex_pb2_grpc
    pb = self.pb
    out = os.path.join(ARGS.out, "replica")
    os.makedirs(out, exist_ok=True)
    server = Server(self.db, out, extra=["--read-db", self.replica_db, "--refresh", "0.2"])
    channel = grpc.insecure_channel("127.0.0.1:%d" % server.port)
    try:
        stub = isodex_pb2_grpc.IsodexStub(channel)
        with open(os.path.join(ARGS.fixture, "models", "freeform-c4.brep"), "rb") as f:
            data = f.read()
        def upload():
            return stub.IndexPart(iter([pb.IndexPartChunk(
                part_id="py/replicated-c4", format=pb.MODEL_FORMAT_BREP, data=data)]),
                timeout=120)
        self.assertEqual(upload().outcome, pb.INDEX_OUTCOME_INDEXED)
        # Unchanged at once: the skip rule asks the primary.
        self.assertEqual(upload().outcome, pb.INDEX_OUTCOME_UNCHANGED)
        def found():
            try:
                stub.GetPart(pb.GetPartRequest(part_id="py/replicated-c4"), timeout=10)
                return True
            except grpc.RpcError as e:
                self.assertEqual(e.code(), grpc.StatusCode.NOT_FOUND, e.details())
                return False
        self.assertTrue(wait_until(found, timeout_s=60, poll_s=0.05), "never replicated")
        def ranked():
            sim = stub.FindSimilarParts(
                pb.FindSimilarPartsRequest(part_id="freeform-c4", top_k=5), timeout=60)
            return "py/replicated-c4" in [x.part_id for x in sim.results]
        self.assertTrue(wait_until(ranked, timeout_s=60, poll_s=0.05), "never ranked")
        stub.DeletePart(pb.DeletePartRequest(part_id="py/replicated-c4"), timeout=10)
        self.assertTrue(wait_until(lambda: not found(), timeout_s=60, poll_s=0.05),
                        "the deletion never reached the replica")
    finally:
        channel.close()
        self.assertEqual(server.stop(), 0)


def main():
    global ARGS
    p = argparse.ArgumentParser()
    for name in ("--isodex", "--fixture", "--proto-dir", "--grpc-proto-dir", "--out"):
        p.add_argument(name, required=True)
    p.add_argument("--pg-uri-file", default="")
    ARGS, rest = p.parse_known_args()
    if ARGS.pg_uri_file:
        PythonClientTest.test_second_server_on_the_store_ranks_the_first_ones_upload = \
            second_server_ranks_the_first_ones_upload
        PythonClientTest.test_replica_serves_the_queries_and_uploads_go_to_the_primary = \
            replica_serves_the_queries_and_uploads_go_to_the_primary
    os.makedirs(ARGS.out, exist_ok=True)
    generate_stubs(ARGS.out)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
