// isodex query: a client of `isodex serve` (query/client.h), one
// subcommand per RPC. JSON by default (the same documents as the local
// commands: `query symmetries` is `show --json`, `query parts` is `parts
// --json`, `query similar` is `similar --json`), a table with --table.
#include <fstream>
#include <iostream>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "core/status_macros.h"
#include "query/client.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/detection_json.h"
#include "tools/part_json.h"
#include "tools/similar_json.h"

namespace isodex::cli {

namespace {

constexpr char kQueryHelp[] =
    "isodex query: call a running `isodex serve`\n"
    "\n"
    "Usage: isodex query SUBCOMMAND [ARGS...] [--server HOST:PORT] [--tls-ca PEM]\n"
    "       [--tls-cert PEM --tls-key PEM] [--token-file FILE] [--deadline S] [--table]\n"
    "\n"
    "Subcommands:\n"
    "  part PART_ID              a part's stored metadata (GetPart)\n"
    "  parts                     the parts, page by page (ListParts)\n"
    "  symmetries PART_ID        a part's stored detection (GetSymmetries)\n"
    "  similar PART_ID           similar parts or patches (FindSimilarParts; or --model FILE)\n"
    "  index FILE --part-id ID   upload a model to index (IndexPart)\n"
    "  rm PART_ID                remove a part (DeletePart)\n"
    "  health [SERVICE]          the grpc.health.v1 status\n"
    "\n"
    "Output: JSON on stdout (--table: a readable table). Exit 0 on success, 1 when the\n"
    "server answers with an error (printed with its status code), 2 on bad usage.\n"
    "Run 'isodex query SUBCOMMAND --help' for the options of a subcommand.\n";

void AddClientOptions(Args& args) {
  const ClientOptions d;
  args.Option("server", "HOST:PORT", "the server", d.server);
  args.Option("tls-ca", "PEM", "CA certificate of the server (enables TLS)");
  args.Option("tls-cert", "PEM", "client certificate (mutual TLS)");
  args.Option("tls-key", "PEM", "client private key (mutual TLS)");
  args.Option("tls-server-name", "NAME", "name to check in the server certificate");
  args.Option("token-file", "FILE", "send the bearer token held by FILE");
  args.Option("deadline", "S", "seconds each call may take", absl::StrCat(d.deadline_s));
  args.Flag("table", "print a readable table instead of JSON");
}

absl::StatusOr<ClientOptions> GetClientOptions(const Args& args) {
  ClientOptions o;
  o.server = args.GetOr("server", o.server);
  o.tls_ca_file = args.GetOr("tls-ca", "");
  o.tls_cert_file = args.GetOr("tls-cert", "");
  o.tls_key_file = args.GetOr("tls-key", "");
  o.tls_server_name = args.GetOr("tls-server-name", "");
  absl::StatusOr<double> deadline = args.GetDouble("deadline", o.deadline_s, 1e-3, 1e6);
  if (!deadline.ok()) return deadline.status();
  o.deadline_s = *deadline;
  if (std::optional<std::string> f = args.Get("token-file")) {
    std::ifstream in(*f);
    if (!in) return absl::InvalidArgumentError(absl::StrCat("--token-file ", *f, ": cannot be read"));
    std::ostringstream s;
    s << in.rdbuf();
    o.token = std::string(absl::StripAsciiWhitespace(s.str()));
    if (o.token.empty())
      return absl::InvalidArgumentError(absl::StrCat("--token-file ", *f, ": holds no token"));
  }
  return o;
}

// The server's error, printed as "isodex query SUB: NOT_FOUND: ..."; exit 1.
absl::Status ServerError(const absl::Status& s) {
  return absl::Status(s.code(), absl::StrCat(absl::StatusCodeToString(s.code()), ": ",
                                             s.message()));
}

void PrintJson(const nlohmann::json& j) { std::cout << j.dump(2) << "\n"; }

std::string PartRow(const PartSummary& s, size_t width) {
  if (s.status == PartStatus::kFailed)
    return absl::StrFormat("%-*s  %-7s  %s\n", width, s.part_id, "failed", s.error);
  return absl::StrFormat("%-*s  %-7s  %6d  %10d  %6d\n", width, s.part_id, "indexed", s.face_count,
                         s.symmetry_count, s.group_count);
}
std::string PartHeader(size_t width) {
  return absl::StrFormat("%-*s  %-7s  %6s  %10s  %6s\n", width, "PART_ID", "STATUS", "FACES",
                         "SYMMETRIES", "GROUPS");
}

std::string DetectionTable(const PartDetection& d) {
  std::ostringstream out;
  out << absl::StrFormat("%s: %s, %zu faces, area %.6g mm2, diagonal %.6g mm\n", d.part.part_id,
                         ModelFormatName(d.model.format), d.model.faces.size(), d.model.area,
                         d.model.diagonal);
  out << absl::StrFormat("  %zu symmetries, %zu groups (%s)\n", d.detection.symmetries.size(),
                         d.detection.groups.size(), d.part.detector_version);
  for (const Symmetry& s : d.detection.symmetries) out << "  " << DescribeSymmetry(s) << "\n";
  for (const SymmetryGroup& g : d.detection.groups)
    out << absl::StrFormat("  group %s order %d: symmetries [%s]\n", GroupTypeName(g.type),
                           g.order, absl::StrJoin(g.members, ","));
  return out.str();
}

nlohmann::json IndexJson(const IndexPartResult& r) {
  return {{"schema", "isodex.index-part/1"},
          {"outcome", r.unchanged ? "unchanged" : "indexed"},
          {"part", PartSummaryJson(r.stored.part)},
          {"detection", DetectionJson(r.stored.model, r.stored.detection)}};
}

absl::StatusOr<std::vector<int32_t>> ParseFaceList(const std::string& text) {
  std::vector<int32_t> faces;
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    int32_t f = 0;
    if (!absl::SimpleAtoi(part, &f))
      return absl::InvalidArgumentError(absl::StrCat(
          "--faces: '", part, "' is not a face index (expected e.g. --faces 3,4,7)"));
    faces.push_back(f);
  }
  return faces;
}

absl::Status QueryPart(const Args& args, QueryClient& c) {
  absl::StatusOr<PartSummary> p = c.GetPart(args.positional()[0]);
  if (!p.ok()) return ServerError(p.status());
  if (args.Has("table")) {
    const size_t width = std::max<size_t>(7, p->part_id.size());
    std::cout << PartHeader(width) << PartRow(*p, width);
  } else {
    PrintJson(PartSummaryJson(*p));
  }
  return absl::OkStatus();
}

void PrintParts(const std::vector<PartSummary>& parts, int64_t total, const std::string& next,
                bool table) {
  if (table) {
    size_t width = 7;
    for (const PartSummary& s : parts) width = std::max(width, std::min<size_t>(s.part_id.size(), 48));
    std::cout << PartHeader(width);
    for (const PartSummary& s : parts) std::cout << PartRow(s, width);
    std::cout << absl::StrFormat("%d of %d parts%s\n", parts.size(), total,
                                 next.empty() ? "" : absl::StrCat("; next page: --page-token ", next));
    return;
  }
  nlohmann::json j = {{"schema", "isodex.parts/1"}, {"parts", nlohmann::json::array()}};
  for (const PartSummary& s : parts) j["parts"].push_back(PartSummaryJson(s));
  j["next_page_token"] = next;
  j["total_count"] = total;
  PrintJson(j);
}

absl::Status QueryParts(const Args& args, QueryClient& c) {
  absl::StatusOr<int64_t> size = args.GetInt("page-size", 100, 1, kMaxPageSize);
  if (!size.ok()) return AsUsageError(size.status());
  if (args.Has("failed") && args.Has("indexed"))
    return UsageError("--failed and --indexed exclude each other");
  ListOptions list;
  list.page_size = static_cast<int32_t>(*size);
  list.page_token = args.GetOr("page-token", "");
  if (args.Has("failed")) list.status = PartStatus::kFailed;
  if (args.Has("indexed")) list.status = PartStatus::kIndexed;
  std::vector<PartSummary> parts;
  int64_t total = 0;
  std::string next;
  do {
    absl::StatusOr<RemoteListPage> page = c.ListParts(list);
    if (!page.ok()) return ServerError(page.status());
    for (PartSummary& s : page->page.parts) parts.push_back(std::move(s));
    total = page->total_count;
    next = list.page_token = page->page.next_page_token;
  } while (args.Has("all") && !list.page_token.empty());
  PrintParts(parts, total, next, args.Has("table"));
  return absl::OkStatus();
}

absl::Status QuerySymmetries(const Args& args, QueryClient& c) {
  absl::StatusOr<PartDetection> d = c.GetSymmetries(args.positional()[0]);
  if (!d.ok()) return ServerError(d.status());
  if (args.Has("table"))
    std::cout << DetectionTable(*d);
  else
    PrintJson(DetectionJson(d->model, d->detection, !args.Has("no-timings")));
  return absl::OkStatus();
}

// The query of `isodex query similar`; a usage error for a bad option.
absl::StatusOr<RemoteSimilarQuery> GetRemoteSimilarQuery(const Args& args) {
  const std::vector<std::string>& pos = args.positional();
  RemoteSimilarQuery q;
  q.model_path = args.GetOr("model", "");
  if (q.model_path.empty() == pos.empty()) return UsageError("give either PART_ID or --model FILE");
  if (!pos.empty()) q.part_id = pos[0];
  absl::StatusOr<int64_t> top = args.GetInt("top", 10, 1, 1000);
  absl::StatusOr<double> min_score = args.GetDouble("min-score", 0.0, 0.0, 1.0);
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError({top.status(), min_score.status()})));
  q.top_k = static_cast<int32_t>(*top);
  q.min_score = *min_score;
  const std::string mirrored = args.GetOr("mirrored", "include");
  if (mirrored == "include") q.mirrored = MirroredMode::kInclude;
  else if (mirrored == "exclude") q.mirrored = MirroredMode::kExclude;
  else if (mirrored == "only") q.mirrored = MirroredMode::kOnly;
  else
    return UsageError(absl::StrCat("--mirrored: unknown value '", mirrored,
                                   "' (known: include, exclude, only)"));
  if (std::optional<std::string> f = args.Get("faces")) {
    absl::StatusOr<std::vector<int32_t>> faces = ParseFaceList(*f);
    if (!faces.ok()) return AsUsageError(faces.status());
    q.faces = *faces;
  }
  return q;
}

void PrintSimilarTable(const SimilarResponse& r) {
  std::cout << absl::StrFormat("%-4s  %-32s  %6s  %-16s  %8s  %8s  %8s\n", "RANK", "PART_ID",
                               "SCORE", "CLASS", "COV_Q", "COV_C", "RMS_MM");
  for (const SimilarResult& s : r.results)
    std::cout << absl::StrFormat("%-4d  %-32s  %6.3f  %-16s  %8.3f  %8.3f  %8.4f\n", s.rank,
                                 s.part_id, s.score,
                                 std::string(IsometryClassName(s.cls)) + (s.mirrored ? "*" : ""),
                                 s.coverage_query, s.coverage_candidate, s.rms_deviation);
  std::cout << absl::StrFormat("%d results (ranking %.1f ms, verification %.1f ms)%s\n",
                               r.results.size(), r.rank_ms, r.verify_ms,
                               r.results.empty() ? "" : "; * = mirrored");
}

absl::Status QuerySimilar(const Args& args, QueryClient& c) {
  ISODEX_ASSIGN_OR_RETURN(const RemoteSimilarQuery q, GetRemoteSimilarQuery(args));
  absl::StatusOr<SimilarResponse> r = c.FindSimilarParts(q);
  if (!r.ok()) return ServerError(r.status());
  if (args.Has("table"))
    PrintSimilarTable(*r);
  else
    PrintJson(SimilarResponseJson(*r));
  return absl::OkStatus();
}

absl::Status QueryIndex(const Args& args, QueryClient& c) {
  const std::string id = args.GetOr("part-id", "");
  if (id.empty()) return UsageError("--part-id ID is required");
  absl::StatusOr<IndexPartResult> r = c.IndexFile(id, args.positional()[0], args.Has("reindex"));
  if (!r.ok()) return ServerError(r.status());
  if (args.Has("table"))
    std::cout << (r->unchanged ? "unchanged: " : "indexed: ") << DetectionTable(r->stored);
  else
    PrintJson(IndexJson(*r));
  return absl::OkStatus();
}

absl::Status QueryRm(const Args& args, QueryClient& c) {
  const std::string& id = args.positional()[0];
  if (absl::Status s = c.DeletePart(id); !s.ok()) return ServerError(s);
  if (args.Has("table"))
    std::cout << "removed " << id << "\n";
  else
    PrintJson({{"removed", id}});
  return absl::OkStatus();
}

absl::Status QueryHealth(const Args& args, QueryClient& c) {
  const std::vector<std::string>& pos = args.positional();
  absl::StatusOr<std::string> h = c.Health(pos.empty() ? "" : pos[0]);
  if (!h.ok()) return ServerError(h.status());
  if (args.Has("table"))
    std::cout << *h << "\n";
  else
    PrintJson({{"status", *h}});
  // The status printed says why.
  return *h == "SERVING" ? absl::OkStatus() : ShownFailure();
}

Args PartArgs() {
  Args args("isodex query part", "isodex query part PART_ID [options]",
            "A part's stored metadata (GetPart), as `isodex parts --json` lists it.");
  args.Positional("PART_ID", "the part");
  return args;
}

Args PartsArgs() {
  Args args("isodex query parts",
            "isodex query parts [--failed] [--page-size N] [--page-token T] [--all]",
            "The server's parts in part id order (ListParts): one page, or every page with\n"
            "--all. The JSON has the next page's token (empty on the last page).");
  args.Flag("failed", "only the parts that failed");
  args.Flag("indexed", "only the parts that were indexed");
  args.Option("page-size", "N", "parts per page, 1..1000", "100");
  args.Option("page-token", "T", "the next_page_token of the previous page");
  args.Flag("all", "follow the tokens through every page");
  return args;
}

Args SymmetriesArgs() {
  Args args("isodex query symmetries", "isodex query symmetries PART_ID [--no-timings] [options]",
            "A part's stored detection (GetSymmetries): the isodex.detect/1 JSON, the same as\n"
            "`isodex show PART_ID --json` on the server's store.");
  args.Positional("PART_ID", "the part");
  args.Flag("no-timings", "write every timing as 0");
  return args;
}

Args SimilarArgs() {
  Args args("isodex query similar",
            "isodex query similar (PART_ID | --model FILE) [--faces 3,4] [--top K] [--min-score X]\n"
            "       [--mirrored include|exclude|only] [options]",
            "Parts similar to a stored part or to a local model file (FindSimilarParts): the\n"
            "isodex.similar/1 JSON of `isodex similar`. A --model is sent to the server,\n"
            "detected there and not stored.");
  args.Positional("PART_ID", "a stored part (or --model FILE)");
  args.Option("model", "FILE", "query with this model file instead of a stored part");
  args.Option("faces", "LIST", "comma-separated face indices: a feature search");
  args.Option("top", "K", "results at most", "10");
  args.Option("min-score", "X", "drop results scoring below X, in [0, 1]", "0");
  args.Option("mirrored", "MODE", "include, exclude or only mirror-image matches", "include");
  return args;
}

Args IndexArgs() {
  Args args("isodex query index", "isodex query index FILE --part-id ID [--reindex] [options]",
            "Uploads a model file (IndexPart, streamed in 1 MiB chunks) and prints the stored\n"
            "part and its detection. A part stored with the same content and detector version\n"
            "is not detected again (outcome \"unchanged\") unless --reindex.");
  args.Positional("FILE", "the model (.step/.stp, .iges/.igs, .brep/.brp)");
  args.Option("part-id", "ID", "the id to store it under");
  args.Flag("reindex", "detect again even when unchanged");
  return args;
}

Args RmArgs() {
  Args args("isodex query rm", "isodex query rm PART_ID [options]",
            "Removes a part from the server's store (DeletePart).");
  args.Positional("PART_ID", "the part");
  return args;
}

Args HealthArgs() {
  Args args("isodex query health", "isodex query health [SERVICE] [options]",
            "The grpc.health.v1 status of the server (or of SERVICE, e.g.\n"
            "isodex.v1.Isodex). Exit 0 when SERVING, 1 otherwise.");
  args.Positional("SERVICE", "a service name (default: the whole server)");
  return args;
}

// One `isodex query` subcommand: its own arguments (the client options are
// added to them), how many positional arguments it takes, and the call.
struct QuerySubcommand {
  const char* name;
  Args (*args)();
  size_t min_positional, max_positional;
  absl::Status (*run)(const Args& args, QueryClient& client);
};

constexpr QuerySubcommand kQuerySubcommands[] = {
    {"part", PartArgs, 1, 1, QueryPart},
    {"parts", PartsArgs, 0, 0, QueryParts},
    {"symmetries", SymmetriesArgs, 1, 1, QuerySymmetries},
    {"similar", SimilarArgs, 0, 1, QuerySimilar},
    {"index", IndexArgs, 1, 1, QueryIndex},
    {"rm", RmArgs, 1, 1, QueryRm},
    {"health", HealthArgs, 0, 1, QueryHealth},
};

// Parses the subcommand's arguments, connects and calls. argv[1] is the
// subcommand's name.
absl::Status RunQuerySubcommand(const QuerySubcommand& sub, int argc, char** argv) {
  Args args = sub.args();
  AddClientOptions(args);
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv, 2)) return *done;
  const size_t n = args.positional().size();
  if (n < sub.min_positional || n > sub.max_positional)
    return UsageError(sub.max_positional == 0
                          ? "takes no positional argument"
                          : absl::StrCat("expects ",
                                         sub.min_positional == sub.max_positional ? "exactly "
                                                                                  : "at most ",
                                         sub.max_positional, " positional argument"));
  absl::StatusOr<ClientOptions> options = GetClientOptions(args);
  if (!options.ok()) return AsUsageError(options.status());
  absl::StatusOr<std::unique_ptr<QueryClient>> client = QueryClient::Connect(*options);
  if (!client.ok()) return AsUsageError(client.status());
  return sub.run(args, **client);
}

}  // namespace

absl::Status RunQuery(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kQueryHelp;
    // Without a subcommand the help is the whole answer, and bad usage.
    return argc < 2 ? UsageError("") : absl::OkStatus();
  }
  const std::string name = argv[1];
  for (const QuerySubcommand& sub : kQuerySubcommands)
    if (name == sub.name) return InCommand("query " + name, RunQuerySubcommand(sub, argc, argv));
  return UsageError("unknown subcommand '" + name + "' (see isodex query --help)");
}

}  // namespace isodex::cli
