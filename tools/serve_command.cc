// isodex serve: the gRPC query service over a store (query/server.h).
#include <iostream>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "indexer/model_work.h"
#include "query/server.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/model_input.h"

namespace isodex::cli {

namespace {

Args ServeArgs(const ServerOptions& defaults) {
  Args args("isodex serve",
            "isodex serve --db DB [--read-db DB] [--listen HOST:PORT] [--tls-cert PEM --tls-key PEM\n"
            "       [--tls-client-ca PEM]] [--insecure [--allow-plaintext-token]]\n"
            "       [--token-file FILE] [--max-upload-mb M]",
            "Serves the store DB (a SQLite file or a postgresql:// URI) over gRPC (proto/isodex/v1/isodex.proto, docs/api.md):\n"
            "parts, symmetries, similar parts, uploads to index, deletion; plus the\n"
            "grpc.health.v1 health service and server reflection. Listens on loopback by\n"
            "default; any other address needs TLS (--tls-cert, --tls-key) unless --insecure\n"
            "is given. With --tls-client-ca, clients must present a certificate signed by\n"
            "that CA (mutual TLS). With --token-file, every call must carry\n"
            "'authorization: Bearer TOKEN'; the token file and the TLS key must not be\n"
            "readable by other users. Uploaded models are detected in isolated worker\n"
            "processes with the sampling options below; give the ones the store was indexed\n"
            "with, so that an unchanged upload is recognised. Uploads beyond --upload-workers\n"
            "+ --upload-queue are refused (RESOURCE_EXHAUSTED); a call given up by its client\n"
            "has its worker killed. Parts written by other processes (indexers, other servers\n"
            "on the same database) are ranked within --refresh seconds plus one rebuild of the\n"
            "similarity snapshot. With --read-db (a read-only PostgreSQL replica), queries read\n"
            "there and uploads and deletions still go to --db. SIGINT or SIGTERM: health turns NOT_SERVING, calls in flight get\n"
            "--grace seconds, then exit 0; health turns NOT_SERVING too if the detector\n"
            "process dies. One log line per call on stderr. Exit 1 when the store cannot be\n"
            "opened or the address cannot be bound, 2 on bad usage.");
  args.Option("db", "DB", "the store: SQLite file or postgresql:// URI (created if missing)");
  args.Option("read-db", "DB", "a read-only replica of --db that queries read (default: --db)");
  args.Option("refresh", "S", "seconds between polls of the store for others' changes",
              absl::StrCat(defaults.refresh_s));
  args.Option("listen", "HOST:PORT", "address to listen on (port 0: any free port)",
              defaults.listen);
  args.Option("tls-cert", "PEM", "server certificate chain (enables TLS)");
  args.Option("tls-key", "PEM", "server private key");
  args.Option("tls-client-ca", "PEM", "require client certificates signed by this CA");
  args.Flag("insecure", "allow a non-loopback address without TLS");
  args.Flag("allow-plaintext-token", "with --insecure: let --token-file tokens travel in clear");
  args.Option("token-file", "FILE", "require this bearer token (the file's content; mode 600)");
  args.Option("max-upload-mb", "M", "largest accepted upload, MiB",
              absl::StrCat(defaults.max_upload_mb));
  args.Option("grace", "S", "seconds calls in flight may take after SIGTERM",
              absl::StrCat(defaults.grace_s));
  args.Option("upload-workers", "N", "uploads detected at once",
              absl::StrCat(defaults.upload_workers));
  args.Option("upload-queue", "N", "uploads that may wait for a worker; more are refused",
              absl::StrCat(defaults.upload_queue));
  args.Option("max-call-time", "S", "longest call, seconds (longer client deadlines are cut)",
              absl::StrCat(defaults.max_call_s));
  args.Option("idle-timeout", "S", "an upload stream silent this long is cancelled, seconds",
              absl::StrCat(defaults.idle_timeout_s));
  args.Option("timeout-per-model", "S", "seconds an upload's detection may take (0: none)",
              absl::StrCat(defaults.limits.timeout_s));
  args.Option("max-memory-mb", "M", "address space limit of an upload's worker, MiB (0: none)",
              absl::StrCat(defaults.limits.max_memory_mb));
  args.Option("max-threads", "N", "request threads at most", absl::StrCat(defaults.max_threads));
  args.Option("port-file", "FILE", "write the bound port to FILE once serving");
  args.Flag("quiet", "no log line per call");
  AddSamplingOptions(args);
  return args;
}

// A usage error for a bad value.
absl::StatusOr<ServerOptions> GetServerOptions(const Args& args, const ServerOptions& defaults) {
  absl::StatusOr<int64_t> upload_mb = args.GetInt("max-upload-mb", defaults.max_upload_mb, 1, 1024);
  absl::StatusOr<double> grace = args.GetDouble("grace", defaults.grace_s, 0, 3600);
  absl::StatusOr<int64_t> workers = args.GetInt("upload-workers", defaults.upload_workers, 1, 64);
  absl::StatusOr<int64_t> queue = args.GetInt("upload-queue", defaults.upload_queue, 0, 4096);
  absl::StatusOr<double> max_call =
      args.GetDouble("max-call-time", defaults.max_call_s, 0.001, 1e7);
  absl::StatusOr<double> idle =
      args.GetDouble("idle-timeout", defaults.idle_timeout_s, 0.001, 1e7);
  absl::StatusOr<double> timeout =
      args.GetDouble("timeout-per-model", defaults.limits.timeout_s, 0, 1e9);
  absl::StatusOr<int64_t> memory =
      args.GetInt("max-memory-mb", defaults.limits.max_memory_mb, 0, 1 << 30);
  absl::StatusOr<int64_t> threads = args.GetInt("max-threads", defaults.max_threads, 4, 4096);
  absl::StatusOr<double> refresh = args.GetDouble("refresh", defaults.refresh_s, 0.01, 3600);
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  ISODEX_RETURN_IF_ERROR(AsUsageError(
      FirstError({upload_mb.status(), grace.status(), workers.status(), queue.status(),
                  max_call.status(), idle.status(), timeout.status(), memory.status(),
                  threads.status(), sampling.status(), refresh.status()})));
  ServerOptions o;
  o.db_path = args.GetOr("db", "");
  o.read_db_path = args.GetOr("read-db", "");
  o.refresh_s = *refresh;
  o.listen = args.GetOr("listen", defaults.listen);
  o.tls_cert_file = args.GetOr("tls-cert", "");
  o.tls_key_file = args.GetOr("tls-key", "");
  o.tls_client_ca_file = args.GetOr("tls-client-ca", "");
  o.insecure = args.Has("insecure");
  o.allow_plaintext_token = args.Has("allow-plaintext-token");
  o.token_file = args.GetOr("token-file", "");
  o.max_upload_mb = *upload_mb;
  o.grace_s = *grace;
  o.upload_workers = static_cast<int32_t>(*workers);
  o.upload_queue = static_cast<int32_t>(*queue);
  o.max_call_s = *max_call;
  o.idle_timeout_s = *idle;
  o.limits.timeout_s = *timeout;
  o.limits.max_memory_mb = *memory;
  o.max_threads = static_cast<int32_t>(*threads);
  o.port_file = args.GetOr("port-file", "");
  o.log_calls = !args.Has("quiet");
  // The bulk indexer's detection and version (isodex index).
  DetectOptions detect;
  detect.seed = sampling->seed;
  o.work = DetectionWork(*sampling, detect);
  o.detector_version = DetectorConfig(ISODEX_DETECTOR_VERSION, *sampling);
  return o;
}

}  // namespace

absl::Status RunServe(int argc, char** argv) {
  const ServerOptions defaults;
  Args args = ServeArgs(defaults);
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (!args.positional().empty()) return UsageError("takes no positional argument");
  ISODEX_ASSIGN_OR_RETURN(const ServerOptions options, GetServerOptions(args, defaults));
  // RunServer checks the options first: its InvalidArgument is bad usage.
  const absl::Status s = RunServer(options);
  return absl::IsInvalidArgument(s) ? AsUsageError(s) : s;
}

}  // namespace isodex::cli
