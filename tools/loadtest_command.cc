// isodex loadtest: a load generator against `isodex serve`
// (query/loadtest.h), and --fill-db to grow a store for it by copying its
// indexed parts under new ids.
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/status_macros.h"
#include "query/loadtest.h"
#include "storage/open_store.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"

namespace isodex::cli {
namespace {

// The indexed parts of `store` that are not copies themselves.
absl::StatusOr<std::vector<std::string>> OriginalParts(PartStore& store) {
  std::vector<std::string> originals;
  ListOptions list;
  list.page_size = kMaxPageSize;
  list.status = PartStatus::kIndexed;
  do {
    ISODEX_ASSIGN_OR_RETURN(const ListPage page, store.List(list));
    for (const PartSummary& s : page.parts)
      if (s.part_id.rfind("copy-", 0) != 0 && s.part_id.rfind("loadtest/", 0) != 0)
        originals.push_back(s.part_id);
    list.page_token = page.next_page_token;
  } while (!list.page_token.empty());
  return originals;
}

// Copies the indexed parts of `db` (not copies themselves) under ids
// "copy-K/ID" until it holds `parts` parts.
absl::Status FillDb(const std::string& db, int64_t parts) {
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(db));
  ISODEX_ASSIGN_OR_RETURN(const std::vector<std::string> originals, OriginalParts(*store));
  if (originals.empty())
    return absl::FailedPreconditionError(
        absl::StrCat(StoreDisplayName(db), ": no indexed part to copy (index models first)"));
  ISODEX_ASSIGN_OR_RETURN(int64_t have, store->Count());
  int64_t copies = 0;
  for (int64_t k = 0; have < parts; ++k) {
    for (const std::string& id : originals) {
      if (have >= parts) break;
      const std::string copy = absl::StrCat("copy-", k, "/", id);
      if (store->GetSummary(copy).ok()) continue;  // from an earlier fill
      ISODEX_ASSIGN_OR_RETURN(PartRecord r, store->Get(id));
      r.part_id = copy;
      ISODEX_RETURN_IF_ERROR(store->Put(r));
      ++have;
      ++copies;
    }
  }
  std::cout << "loadtest: " << StoreDisplayName(db) << " holds " << have << " parts (" << copies
            << " copies added of " << originals.size() << " indexed parts)\n";
  return absl::OkStatus();
}

Args LoadTestArgs(const LoadOptions& d) {
  Args args("isodex loadtest",
            "isodex loadtest [--server HOST:PORT] [--clients N] [--duration S]\n"
            "       [--mix symmetries=1,part=0,list=0,similar=0,index=0,unknown=0]\n"
            "       [--upload FILE]... [--sample-parts N] [--json]\n"
            "       isodex loadtest --fill-db DB --parts N",
            "Calls a running `isodex serve` from N client threads (each with its own\n"
            "channel) for S seconds with a weighted mix of calls, and reports per method the\n"
            "calls, failures by status code, QPS and latency percentiles (successful calls).\n"
            "The parts queried are every indexed part the server lists (or --sample-parts\n"
            "of them, drawn at random). 'unknown' is a\n"
            "GetSymmetries of a missing part (NOT_FOUND is its success). 'index' uploads the\n"
            "--upload files under ids loadtest/<client>/<stem>, detected again each time.\n"
            "Exit 0 when no call failed, 1 otherwise.\n"
            "--fill-db DB --parts N copies the indexed parts of DB (a SQLite file or a\n"
            "postgresql:// URI) under ids\n"
            "copy-K/<id> until it holds N parts (a large store for the benchmark).");
  args.Option("server", "HOST:PORT", "the server", d.client.server);
  args.Option("tls-ca", "PEM", "CA certificate of the server (enables TLS)");
  args.Option("token-file", "FILE", "send the bearer token held by FILE");
  args.Option("deadline", "S", "seconds each call may take", absl::StrCat(d.client.deadline_s));
  args.Option("clients", "N", "client threads", absl::StrCat(d.clients));
  args.Option("duration", "S", "seconds of load", absl::StrCat(d.duration_s));
  args.Option("mix", "LIST", "call weights", "symmetries=1");
  args.Option("upload", "FILE", "a model for IndexPart calls (repeatable, comma-separated)");
  args.Option("top", "K", "top_k of FindSimilarParts", absl::StrCat(d.similar_top_k));
  args.Option("sample-parts", "N", "query N parts drawn at random from those listed (0: all)", "0");
  args.Option("pause-ms", "MS", "pause of each client between calls", "0");
  args.Option("seed", "S", "seed of the call mix", "1");
  args.Flag("json", "print the report as JSON");
  args.Option("fill-db", "DB", "grow this store by copying its parts (no server)");
  args.Option("parts", "N", "with --fill-db: parts the store should hold");
  return args;
}

// --mix: NAME=WEIGHT,... into the weights of `o` (symmetries 0 unless named).
absl::Status ParseMix(const std::string& mix, LoadOptions& o) {
  o.w_symmetries = 0;
  for (absl::string_view item : absl::StrSplit(mix, ',')) {
    std::pair<std::string, std::string> kv = absl::StrSplit(item, absl::MaxSplits('=', 1));
    double w = 0;
    if (!absl::SimpleAtod(kv.second, &w) || w < 0)
      return UsageError(absl::StrCat("--mix: '", item, "' is not NAME=WEIGHT with a weight >= 0"));
    if (kv.first == "symmetries") o.w_symmetries = w;
    else if (kv.first == "part") o.w_get_part = w;
    else if (kv.first == "list") o.w_list = w;
    else if (kv.first == "similar") o.w_similar = w;
    else if (kv.first == "index") o.w_index = w;
    else if (kv.first == "unknown") o.w_unknown = w;
    else
      return UsageError(absl::StrCat("--mix: unknown call '", kv.first,
                                     "' (known: symmetries, part, list, similar, index, unknown)"));
  }
  return absl::OkStatus();
}

// The load's options; a usage error for a bad value or token file.
absl::StatusOr<LoadOptions> GetLoadOptions(const Args& args) {
  LoadOptions o;
  o.client.server = args.GetOr("server", o.client.server);
  o.client.tls_ca_file = args.GetOr("tls-ca", "");
  if (std::optional<std::string> f = args.Get("token-file")) {
    std::ifstream in(*f);
    std::ostringstream s;
    s << in.rdbuf();
    o.client.token = std::string(absl::StripAsciiWhitespace(s.str()));
    if (!in || o.client.token.empty())
      return UsageError(absl::StrCat("--token-file ", *f, ": no token read"));
  }
  absl::StatusOr<double> deadline = args.GetDouble("deadline", o.client.deadline_s, 1e-3, 1e6);
  absl::StatusOr<int64_t> clients = args.GetInt("clients", o.clients, 1, 1024);
  absl::StatusOr<double> duration = args.GetDouble("duration", o.duration_s, 0.01, 1e6);
  absl::StatusOr<int64_t> top = args.GetInt("top", o.similar_top_k, 1, 1000);
  absl::StatusOr<double> pause = args.GetDouble("pause-ms", 0, 0, 1e6);
  absl::StatusOr<int64_t> sample = args.GetInt("sample-parts", 0, 0, 100'000'000);
  absl::StatusOr<int64_t> seed = args.GetInt("seed", 1, 0, INT64_MAX);
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError({deadline.status(), clients.status(),
                                                  duration.status(), top.status(),
                                                  pause.status(), seed.status(),
                                                  sample.status()})));
  o.sample_parts = static_cast<int32_t>(*sample);
  o.client.deadline_s = *deadline;
  o.clients = static_cast<int32_t>(*clients);
  o.duration_s = *duration;
  o.similar_top_k = static_cast<int32_t>(*top);
  o.pause_ms = *pause;
  o.seed = static_cast<uint64_t>(*seed);
  ISODEX_RETURN_IF_ERROR(ParseMix(args.GetOr("mix", "symmetries=1"), o));
  if (std::optional<std::string> u = args.Get("upload"))
    for (absl::string_view f : absl::StrSplit(*u, ',', absl::SkipEmpty()))
      o.upload_files.emplace_back(f);
  return o;
}

nlohmann::json LoadReportJson(const LoadReport& report) {
  nlohmann::json methods = nlohmann::json::array();
  for (const MethodStats& m : report.methods)
    methods.push_back({{"method", m.method}, {"calls", m.calls}, {"ok", m.ok},
                       {"errors", m.errors}, {"first_error", m.first_error}, {"qps", m.qps},
                       {"mean_ms", m.mean_ms}, {"p50_ms", m.p50_ms}, {"p90_ms", m.p90_ms},
                       {"p99_ms", m.p99_ms}, {"max_ms", m.max_ms}});
  return {{"schema", "isodex.loadtest/1"},
          {"clients", report.clients},
          {"wall_s", report.wall_s},
          {"parts", report.parts},
          {"calls", report.calls},
          {"failed", report.failed},
          {"methods", methods}};
}

}  // namespace

absl::Status RunLoadTest(int argc, char** argv) {
  Args args = LoadTestArgs(LoadOptions());
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (std::optional<std::string> db = args.Get("fill-db")) {
    absl::StatusOr<int64_t> parts = args.GetInt("parts", 0, 1, 100'000'000);
    if (!parts.ok() || !args.Has("parts")) return UsageError("--fill-db needs --parts N (N >= 1)");
    return FillDb(*db, *parts);
  }
  ISODEX_ASSIGN_OR_RETURN(const LoadOptions options, GetLoadOptions(args));
  absl::StatusOr<LoadReport> report = RunLoad(options);
  // RunLoad checks the options first: its InvalidArgument is bad usage.
  if (absl::IsInvalidArgument(report.status())) return AsUsageError(report.status());
  if (!report.ok()) return report.status();
  if (args.Has("json"))
    std::cout << LoadReportJson(*report).dump(2) << "\n";
  else
    std::cout << FormatLoadReport(*report);
  // The report shows the failed calls.
  return report->failed == 0 ? absl::OkStatus() : ShownFailure();
}

}  // namespace isodex::cli
