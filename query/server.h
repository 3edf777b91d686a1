// The isodex gRPC server (proto/isodex/v1/isodex.proto): the Isodex
// service over a part store, plus grpc.health.v1 and server reflection.
// No gRPC or protobuf type in this header: tools/ calls RunServer only.
#ifndef ISODEX_QUERY_SERVER_H_
#define ISODEX_QUERY_SERVER_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "indexer/worker_process.h"

namespace isodex {

struct ServerOptions {
  // The store: a SQLite file or a postgresql:// URI (created when
  // missing). Uploads and deletions are written to it. Required.
  std::string db_path;
  // Where queries read (the similarity snapshot, GetPart, ListParts...):
  // a read-only replica of db_path (a PostgreSQL hot standby), opened
  // read-only. Empty: db_path. Parts written through this server show in
  // queries once the replica has replayed them.
  std::string read_db_path;
  // host:port to listen on; port 0 picks a free one (see port_file). Only
  // loopback (127.x.x.x, localhost, [::1]) or unix: addresses without TLS,
  // unless `insecure`.
  std::string listen = "127.0.0.1:50051";
  // PEM files: server certificate chain and key (TLS), and the CA that
  // client certificates must chain to (mutual TLS: a client without a
  // valid certificate is refused during the handshake).
  std::string tls_cert_file, tls_key_file, tls_client_ca_file;
  // Serve without TLS on a non-loopback address.
  bool insecure = false;
  // A file holding one bearer token; when set, every Isodex call must carry
  // "authorization: Bearer TOKEN" (else UNAUTHENTICATED). Health and
  // reflection stay open. The file (and the TLS key) must not be readable
  // or writable by other users. The token is checked on the call's
  // metadata, before its message is read, except on plaintext addresses
  // that gRPC's local credentials do not cover (127.x.x.x other than
  // 127.0.0.1, --insecure): there the handler checks it.
  std::string token_file;
  // With `insecure` and a token: allow the token to travel in clear.
  bool allow_plaintext_token = false;
  // Largest upload (IndexPart stream, FindSimilarParts model), MiB.
  int64_t max_upload_mb = 64;
  // On SIGINT/SIGTERM, calls in flight get this long to finish.
  double grace_s = 10.0;
  // Uploaded models detected at once (each in its own worker process).
  int32_t upload_workers = 1;
  // Uploads (IndexPart, FindSimilarParts with a model) that may wait for
  // a worker; beyond upload_workers + upload_queue in progress, a new one
  // is RESOURCE_EXHAUSTED before its stream is read. Each holds its
  // upload in memory.
  int32_t upload_queue = 8;
  // Longest call, seconds: a client's deadline beyond it is cut to it.
  double max_call_s = 900.0;
  // An IndexPart stream that sends nothing for this long is cancelled.
  double idle_timeout_s = 30.0;
  // Caps on one FindSimilarParts call: results (top_k; each is a
  // candidate verified) and distinct query faces (face_ids).
  int32_t max_top_k = 100;
  int32_t max_query_faces = 64;
  // How often the store is polled for changes made by other processes
  // (isodex index, other servers on the same database); a change rebuilds
  // the similarity snapshot, so a query sees a change at most refresh_s
  // plus one rebuild after its commit. Seconds, > 0.
  double refresh_s = 1.0;
  // Where the private upload directory is made; empty: $TMPDIR, else /tmp.
  std::string upload_root;
  // Limits of each upload's worker process.
  WorkerLimits limits;
  // The detection run on uploads (indexer/model_work.h: DetectionWork) and
  // the detector version stored with them: the bulk indexer's, so both
  // skip a part stored with the same content and version.
  ModelWork work;
  std::string detector_version;
  // Request-handling threads at most.
  int32_t max_threads = 64;
  // When set, the bound port is written to this file (then renamed into
  // place) once the server accepts calls.
  std::string port_file;
  // One line per call on stderr.
  bool log_calls = true;
};

// Checks the options (InvalidArgument naming the option), starts the
// upload detector process, reads the secrets, opens the store and serves
// until SIGINT or SIGTERM; then health turns NOT_SERVING, new calls get
// UNAVAILABLE, calls in flight get grace_s to finish, and it returns OK.
// Call it from a single-threaded process that has not run OpenCASCADE:
// the detector process is forked first, before any secret is read and
// before gRPC starts its threads (FailedPrecondition when other threads
// run). Blocks SIGINT and SIGTERM in the calling thread while it runs. If
// the detector process dies, uploads are UNAVAILABLE and health turns
// NOT_SERVING.
absl::Status RunServer(const ServerOptions& options);

// Whether `listen` (host:port or unix:path) is a loopback or local
// address.
bool IsLoopbackAddress(const std::string& listen);

}  // namespace isodex

#endif  // ISODEX_QUERY_SERVER_H_
