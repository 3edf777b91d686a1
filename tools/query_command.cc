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
#include "query/client.h"
#include "tools/args.h"
#include "tools/commands.h"
#include "tools/detection_json.h"
#include "tools/output.h"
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

// The server's error: "isodex query: NOT_FOUND: ..."; exit 1.
int ServerError(const std::string& sub, const absl::Status& s) {
  std::cerr << "isodex query " << sub << ": " << absl::StatusCodeToString(s.code()) << ": "
            << s.message() << "\n";
  return kExitFailure;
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

}  // namespace

int RunQuery(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::cout << kQueryHelp;
    return argc < 2 ? kExitUsage : kExitOk;
  }
  const std::string sub = argv[1];
  const std::string name = "query " + sub;
  std::unique_ptr<Args> args;
  size_t min_pos = 0, max_pos = 0;
  if (sub == "part") {
    args = std::make_unique<Args>("isodex query part", "isodex query part PART_ID [options]",
                                  "A part's stored metadata (GetPart), as `isodex parts --json` lists it.");
    args->Positional("PART_ID", "the part");
    min_pos = max_pos = 1;
  } else if (sub == "parts") {
    args = std::make_unique<Args>(
        "isodex query parts", "isodex query parts [--failed] [--page-size N] [--page-token T] [--all]",
        "The server's parts in part id order (ListParts): one page, or every page with\n"
        "--all. The JSON has the next page's token (empty on the last page).");
    args->Flag("failed", "only the parts that failed");
    args->Flag("indexed", "only the parts that were indexed");
    args->Option("page-size", "N", "parts per page, 1..1000", "100");
    args->Option("page-token", "T", "the next_page_token of the previous page");
    args->Flag("all", "follow the tokens through every page");
  } else if (sub == "symmetries") {
    args = std::make_unique<Args>(
        "isodex query symmetries", "isodex query symmetries PART_ID [--no-timings] [options]",
        "A part's stored detection (GetSymmetries): the isodex.detect/1 JSON, the same as\n"
        "`isodex show PART_ID --json` on the server's store.");
    args->Positional("PART_ID", "the part");
    args->Flag("no-timings", "write every timing as 0");
    min_pos = max_pos = 1;
  } else if (sub == "similar") {
    args = std::make_unique<Args>(
        "isodex query similar",
        "isodex query similar (PART_ID | --model FILE) [--faces 3,4] [--top K] [--min-score X]\n"
        "       [--mirrored include|exclude|only] [options]",
        "Parts similar to a stored part or to a local model file (FindSimilarParts): the\n"
        "isodex.similar/1 JSON of `isodex similar`. A --model is sent to the server,\n"
        "detected there and not stored.");
    args->Positional("PART_ID", "a stored part (or --model FILE)");
    args->Option("model", "FILE", "query with this model file instead of a stored part");
    args->Option("faces", "LIST", "comma-separated face indices: a feature search");
    args->Option("top", "K", "results at most", "10");
    args->Option("min-score", "X", "drop results scoring below X, in [0, 1]", "0");
    args->Option("mirrored", "MODE", "include, exclude or only mirror-image matches", "include");
    max_pos = 1;
  } else if (sub == "index") {
    args = std::make_unique<Args>(
        "isodex query index", "isodex query index FILE --part-id ID [--reindex] [options]",
        "Uploads a model file (IndexPart, streamed in 1 MiB chunks) and prints the stored\n"
        "part and its detection. A part stored with the same content and detector version\n"
        "is not detected again (outcome \"unchanged\") unless --reindex.");
    args->Positional("FILE", "the model (.step/.stp, .iges/.igs, .brep/.brp)");
    args->Option("part-id", "ID", "the id to store it under");
    args->Flag("reindex", "detect again even when unchanged");
    min_pos = max_pos = 1;
  } else if (sub == "rm") {
    args = std::make_unique<Args>("isodex query rm", "isodex query rm PART_ID [options]",
                                  "Removes a part from the server's store (DeletePart).");
    args->Positional("PART_ID", "the part");
    min_pos = max_pos = 1;
  } else if (sub == "health") {
    args = std::make_unique<Args>("isodex query health", "isodex query health [SERVICE] [options]",
                                  "The grpc.health.v1 status of the server (or of SERVICE, e.g.\n"
                                  "isodex.v1.Isodex). Exit 0 when SERVING, 1 otherwise.");
    args->Positional("SERVICE", "a service name (default: the whole server)");
    max_pos = 1;
  } else {
    std::cerr << "isodex query: unknown subcommand '" << sub << "' (see isodex query --help)\n";
    return kExitUsage;
  }
  AddClientOptions(*args);
  if (absl::Status s = args->Parse(argc, argv, 2); !s.ok()) {
    PrintError(name, s);
    return kExitUsage;
  }
  if (args->help_requested()) {
    std::cout << args->Help();
    return kExitOk;
  }
  const std::vector<std::string>& pos = args->positional();
  if (pos.size() < min_pos || pos.size() > max_pos) {
    PrintError(name, absl::InvalidArgumentError(
                         max_pos == 0 ? "takes no positional argument"
                                      : absl::StrCat("expects ", min_pos == max_pos ? "exactly " : "at most ",
                                                     max_pos, " positional argument")));
    return kExitUsage;
  }
  absl::StatusOr<ClientOptions> options = GetClientOptions(*args);
  if (!options.ok()) {
    PrintError(name, options.status());
    return kExitUsage;
  }
  absl::StatusOr<std::unique_ptr<QueryClient>> client = QueryClient::Connect(*options);
  if (!client.ok()) {
    PrintError(name, client.status());
    return kExitUsage;
  }
  QueryClient& c = **client;
  const bool table = args->Has("table");

  if (sub == "part") {
    absl::StatusOr<PartSummary> p = c.GetPart(pos[0]);
    if (!p.ok()) return ServerError(sub, p.status());
    if (table)
      std::cout << PartHeader(std::max<size_t>(7, p->part_id.size())) << PartRow(*p, std::max<size_t>(7, p->part_id.size()));
    else
      PrintJson(PartSummaryJson(*p));
    return kExitOk;
  }
  if (sub == "parts") {
    ListOptions list;
    absl::StatusOr<int64_t> size = args->GetInt("page-size", 100, 1, kMaxPageSize);
    if (!size.ok()) {
      PrintError(name, size.status());
      return kExitUsage;
    }
    if (args->Has("failed") && args->Has("indexed")) {
      PrintError(name, absl::InvalidArgumentError("--failed and --indexed exclude each other"));
      return kExitUsage;
    }
    list.page_size = static_cast<int32_t>(*size);
    list.page_token = args->GetOr("page-token", "");
    if (args->Has("failed")) list.status = PartStatus::kFailed;
    if (args->Has("indexed")) list.status = PartStatus::kIndexed;
    std::vector<PartSummary> parts;
    int64_t total = 0;
    std::string next;
    do {
      absl::StatusOr<RemoteListPage> page = c.ListParts(list);
      if (!page.ok()) return ServerError(sub, page.status());
      for (PartSummary& s : page->page.parts) parts.push_back(std::move(s));
      total = page->total_count;
      next = list.page_token = page->page.next_page_token;
    } while (args->Has("all") && !list.page_token.empty());
    if (table) {
      size_t width = 7;
      for (const PartSummary& s : parts) width = std::max(width, std::min<size_t>(s.part_id.size(), 48));
      std::cout << PartHeader(width);
      for (const PartSummary& s : parts) std::cout << PartRow(s, width);
      std::cout << absl::StrFormat("%d of %d parts%s\n", parts.size(), total,
                                   next.empty() ? "" : absl::StrCat("; next page: --page-token ", next));
      return kExitOk;
    }
    nlohmann::json j = {{"schema", "isodex.parts/1"}, {"parts", nlohmann::json::array()}};
    for (const PartSummary& s : parts) j["parts"].push_back(PartSummaryJson(s));
    j["next_page_token"] = next;
    j["total_count"] = total;
    PrintJson(j);
    return kExitOk;
  }
  if (sub == "symmetries") {
    absl::StatusOr<PartDetection> d = c.GetSymmetries(pos[0]);
    if (!d.ok()) return ServerError(sub, d.status());
    if (table)
      std::cout << DetectionTable(*d);
    else
      PrintJson(DetectionJson(d->model, d->detection, !args->Has("no-timings")));
    return kExitOk;
  }
  if (sub == "similar") {
    RemoteSimilarQuery q;
    q.model_path = args->GetOr("model", "");
    if (q.model_path.empty() == pos.empty()) {
      PrintError(name, absl::InvalidArgumentError("give either PART_ID or --model FILE"));
      return kExitUsage;
    }
    if (!pos.empty()) q.part_id = pos[0];
    absl::StatusOr<int64_t> top = args->GetInt("top", 10, 1, 1000);
    absl::StatusOr<double> min_score = args->GetDouble("min-score", 0.0, 0.0, 1.0);
    for (const absl::Status& s : {top.status(), min_score.status()})
      if (!s.ok()) {
        PrintError(name, s);
        return kExitUsage;
      }
    q.top_k = static_cast<int32_t>(*top);
    q.min_score = *min_score;
    const std::string mirrored = args->GetOr("mirrored", "include");
    if (mirrored == "include") q.mirrored = MirroredMode::kInclude;
    else if (mirrored == "exclude") q.mirrored = MirroredMode::kExclude;
    else if (mirrored == "only") q.mirrored = MirroredMode::kOnly;
    else {
      PrintError(name, absl::InvalidArgumentError(absl::StrCat(
                           "--mirrored: unknown value '", mirrored, "' (known: include, exclude, only)")));
      return kExitUsage;
    }
    if (std::optional<std::string> f = args->Get("faces")) {
      absl::StatusOr<std::vector<int32_t>> faces = ParseFaceList(*f);
      if (!faces.ok()) {
        PrintError(name, faces.status());
        return kExitUsage;
      }
      q.faces = *faces;
    }
    absl::StatusOr<SimilarResponse> r = c.FindSimilarParts(q);
    if (!r.ok()) return ServerError(sub, r.status());
    if (!table) {
      PrintJson(SimilarResponseJson(*r));
      return kExitOk;
    }
    std::cout << absl::StrFormat("%-4s  %-32s  %6s  %-16s  %8s  %8s  %8s\n", "RANK", "PART_ID",
                                 "SCORE", "CLASS", "COV_Q", "COV_C", "RMS_MM");
    for (const SimilarResult& s : r->results)
      std::cout << absl::StrFormat("%-4d  %-32s  %6.3f  %-16s  %8.3f  %8.3f  %8.4f\n", s.rank,
                                   s.part_id, s.score,
                                   std::string(IsometryClassName(s.cls)) + (s.mirrored ? "*" : ""),
                                   s.coverage_query, s.coverage_candidate, s.rms_deviation);
    std::cout << absl::StrFormat("%d results (ranking %.1f ms, verification %.1f ms)%s\n",
                                 r->results.size(), r->rank_ms, r->verify_ms,
                                 r->results.empty() ? "" : "; * = mirrored");
    return kExitOk;
  }
  if (sub == "index") {
    const std::string id = args->GetOr("part-id", "");
    if (id.empty()) {
      PrintError(name, absl::InvalidArgumentError("--part-id ID is required"));
      return kExitUsage;
    }
    absl::StatusOr<IndexPartResult> r = c.IndexFile(id, pos[0], args->Has("reindex"));
    if (!r.ok()) return ServerError(sub, r.status());
    if (table)
      std::cout << (r->unchanged ? "unchanged: " : "indexed: ") << DetectionTable(r->stored);
    else
      PrintJson(IndexJson(*r));
    return kExitOk;
  }
  if (sub == "rm") {
    if (absl::Status s = c.DeletePart(pos[0]); !s.ok()) return ServerError(sub, s);
    if (table)
      std::cout << "removed " << pos[0] << "\n";
    else
      PrintJson({{"removed", pos[0]}});
    return kExitOk;
  }
  // health
  absl::StatusOr<std::string> h = c.Health(pos.empty() ? "" : pos[0]);
  if (!h.ok()) return ServerError(sub, h.status());
  if (table)
    std::cout << *h << "\n";
  else
    PrintJson({{"status", *h}});
  return *h == "SERVING" ? kExitOk : kExitFailure;
}

}  // namespace isodex::cli
