// isodex parts, show, rm, compact: reading and editing the store that
// `isodex index` fills. parts and show open it read-only, so they work
// while an indexer writes.
#include <algorithm>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/status_macros.h"
#include "query/similar_search.h"
#include "storage/open_store.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/detection_json.h"
#include "tools/model_input.h"
#include "tools/part_json.h"

namespace isodex::cli {
namespace {

constexpr char kDbHelp[] =
    "the database written by isodex index: a SQLite file or a postgresql:// URI";

std::string UtcTime(int64_t unix_seconds) {
  const std::time_t t = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%d %H:%M:%S UTC", &tm);
  return text;
}

// Parses the common arguments; returns the status to end the command with
// on bad usage or help.
std::optional<absl::Status> ParseStoreArgs(Args& args, int argc, char** argv,
                                           size_t min_positional, size_t max_positional) {
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return done;
  const size_t n = args.positional().size();
  if (n < min_positional || n > max_positional)
    return UsageError(min_positional == 0   ? "takes no positional argument"
                      : max_positional == 1 ? "expects exactly one PART_ID"
                                            : "expects at least one PART_ID");
  if (!args.Get("db") || args.Get("db")->empty()) return UsageError("--db DB is required");
  return std::nullopt;
}

absl::StatusOr<std::unique_ptr<PartStore>> OpenStore(const Args& args, bool read_only) {
  OpenStoreOptions options;
  options.read_only = read_only;
  options.create = false;
  return OpenPartStore(*args.Get("db"), options);
}

// Every part of the store, in part id order (--failed: the failed ones).
absl::StatusOr<std::vector<PartSummary>> ListAllParts(PartStore& store, bool failed_only) {
  ListOptions list;
  list.page_size = kMaxPageSize;
  if (failed_only) list.status = PartStatus::kFailed;
  std::vector<PartSummary> parts;
  do {
    ISODEX_ASSIGN_OR_RETURN(ListPage page, store.List(list));
    for (PartSummary& s : page.parts) parts.push_back(std::move(s));
    list.page_token = page.next_page_token;
  } while (!list.page_token.empty());
  return parts;
}

std::string PartsTable(const std::vector<PartSummary>& parts) {
  size_t width = 7;
  for (const PartSummary& s : parts) width = std::max(width, std::min<size_t>(s.part_id.size(), 48));
  std::ostringstream out;
  int64_t failed = 0;
  out << absl::StrFormat("%-*s  %-7s  %6s  %10s  %6s\n", width, "PART_ID", "STATUS", "FACES",
                         "SYMMETRIES", "GROUPS");
  for (const PartSummary& s : parts) {
    if (s.status == PartStatus::kFailed) {
      ++failed;
      out << absl::StrFormat("%-*s  %-7s  %s\n", width, s.part_id, "failed", s.error);
    } else {
      out << absl::StrFormat("%-*s  %-7s  %6d  %10d  %6d\n", width, s.part_id, "indexed",
                             s.face_count, s.symmetry_count, s.group_count);
    }
  }
  out << absl::StrFormat("%d parts (%d indexed, %d failed)\n", parts.size(),
                         static_cast<int64_t>(parts.size()) - failed, failed);
  return out.str();
}

// The summary `isodex show` prints without --json.
std::string ShowSummary(const PartRecord& r) {
  std::ostringstream out;
  out << absl::StrFormat("%s: %s %s (%s)\n", r.part_id, PartStatusName(r.status),
                         UtcTime(r.indexed_at_unix), r.detector_version);
  out << absl::StrFormat("  source %s\n  sha256 %s\n", r.source_path, r.sha256);
  if (r.status == PartStatus::kFailed) {
    out << "  error: " << r.error << "\n";
    return out.str();
  }
  const Detection& d = r.detection;
  out << absl::StrFormat("  %s, %zu faces, area %.6g mm2, diagonal %.6g mm\n",
                         ModelFormatName(r.model.format), r.model.faces.size(), r.model.area,
                         r.model.diagonal);
  out << absl::StrFormat("  %d net points (h = %.4g mm), %zu symmetries, %zu groups (%.0f ms)\n",
                         d.net_points, d.spacing, d.symmetries.size(), d.groups.size(),
                         d.timings.total_ms);
  for (const Symmetry& s : d.symmetries) out << "  " << DescribeSymmetry(s) << "\n";
  for (const SymmetryGroup& g : d.groups)
    out << absl::StrFormat("  group %s order %d: symmetries [%s]\n", GroupTypeName(g.type),
                           g.order, absl::StrJoin(g.members, ","));
  return out.str();
}

}  // namespace

absl::Status RunParts(int argc, char** argv) {
  Args args("isodex parts", "isodex parts --db DB [--failed] [--json]",
            "Lists the parts of the database, in part id order: status, faces,\n"
            "symmetries and groups, or the reason a part failed.");
  args.Option("db", "DB", kDbHelp);
  args.Flag("failed", "only the parts that failed, with their reasons");
  args.Flag("json", "write isodex.parts/1 JSON to stdout");
  if (std::optional<absl::Status> done = ParseStoreArgs(args, argc, argv, 0, 0)) return *done;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store,
                          OpenStore(args, /*read_only=*/true));
  ISODEX_ASSIGN_OR_RETURN(const std::vector<PartSummary> parts,
                          ListAllParts(*store, args.Has("failed")));
  if (args.Has("json")) {
    nlohmann::json j = {{"schema", "isodex.parts/1"}, {"parts", nlohmann::json::array()}};
    for (const PartSummary& s : parts) j["parts"].push_back(PartSummaryJson(s));
    std::cout << j.dump(2) << "\n";
    return absl::OkStatus();
  }
  std::cout << PartsTable(parts);
  return absl::OkStatus();
}

absl::Status RunShow(int argc, char** argv) {
  Args args("isodex show", "isodex show PART_ID --db DB [--json] [--no-timings]",
            "The stored detection of one part: a summary, or with --json the\n"
            "isodex.detect/1 JSON that `isodex detect --json` writes for its file.");
  args.Positional("PART_ID", "the part (see isodex parts)");
  args.Option("db", "DB", kDbHelp);
  args.Flag("json", "write isodex.detect/1 JSON to stdout");
  args.Flag("no-timings", "write every timing as 0 (as isodex detect --no-timings)");
  if (std::optional<absl::Status> done = ParseStoreArgs(args, argc, argv, 1, 1)) return *done;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store,
                          OpenStore(args, /*read_only=*/true));
  const std::string& id = args.positional()[0];
  ISODEX_ASSIGN_OR_RETURN(const PartRecord r, store->Get(id));
  if (!args.Has("json")) {
    std::cout << ShowSummary(r);
    return absl::OkStatus();
  }
  if (r.status == PartStatus::kFailed)
    return absl::FailedPreconditionError(
        absl::StrCat("part '", id, "' failed to index: ", r.error));
  std::cout << DetectionJson(r.model, r.detection, !args.Has("no-timings")).dump(2) << "\n";
  return absl::OkStatus();
}

absl::Status RunRm(int argc, char** argv) {
  Args args("isodex rm", "isodex rm PART_ID... --db DB",
            "Removes parts and everything stored with them.");
  args.Positional("PART_ID", "a part to remove (several may be given)");
  args.Option("db", "DB", kDbHelp);
  if (std::optional<absl::Status> done = ParseStoreArgs(args, argc, argv, 1, SIZE_MAX))
    return *done;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store,
                          OpenStore(args, /*read_only=*/false));
  // A part that cannot be removed is reported and the others still are.
  bool failed = false;
  for (const std::string& id : args.positional()) {
    if (absl::Status s = store->Delete(id); !s.ok()) {
      std::cerr << "isodex rm: " << s.message() << "\n";
      failed = true;
      continue;
    }
    std::cout << "removed " << id << "\n";
  }
  return failed ? ShownFailure() : absl::OkStatus();
}

// The bytes of the database file and its write-ahead log (0 for a
// PostgreSQL database, whose files are the server's).
int64_t StoreBytes(const std::string& db) {
  int64_t bytes = 0;
  if (IsPostgresUri(db)) return 0;
  for (const std::string& path : {db, db + "-wal"}) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (!ec) bytes += static_cast<int64_t>(size);
  }
  return bytes;
}

absl::Status RunCompact(int argc, char** argv) {
  Args args("isodex compact", "isodex compact --db DB",
            "Rewrites every indexed part of a database in the compact form that\n"
            "isodex index stores (docs/schema.md): its net thinned to what\n"
            "verification uses and its signatures quantised into one blob, its\n"
            "faces and its detection in one blob each; then vacuums the file.\n"
            "For databases indexed by builds before schema version 4, without\n"
            "detecting anything again (isodex index --reindex does the same by\n"
            "detecting every part again). Stop servers and indexers on the\n"
            "database first.");
  args.Option("db", "DB", kDbHelp);
  if (std::optional<absl::Status> done = ParseStoreArgs(args, argc, argv, 0, 0)) return *done;
  const std::string db = *args.Get("db");
  const int64_t before = StoreBytes(db);
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store,
                          OpenStore(args, /*read_only=*/false));
  ISODEX_ASSIGN_OR_RETURN(const std::vector<PartSummary> parts,
                          ListAllParts(*store, /*failed_only=*/false));
  int64_t rewritten = 0, points_before = 0, points_after = 0;
  for (const PartSummary& p : parts) {
    if (p.status != PartStatus::kIndexed) continue;
    ISODEX_ASSIGN_OR_RETURN(PartRecord r, store->Get(p.part_id));
    points_before += p.signature_count;
    ThinRecordSignatures(&r, kStoredNetPoints);
    for (const FaceSignatures& f : r.signatures) points_after += static_cast<int64_t>(f.points.size());
    ISODEX_RETURN_IF_ERROR(store->Put(r));
    ++rewritten;
  }
  ISODEX_RETURN_IF_ERROR(CompactStore(*store));
  store.reset();
  const int64_t after = StoreBytes(db);
  std::cout << absl::StrFormat("compacted %d parts (%d net points -> %d)", rewritten,
                               points_before, points_after);
  if (IsPostgresUri(db)) {
    std::cout << ", vacuumed\n";
  } else {
    std::cout << absl::StrFormat(": %.1f MB -> %.1f MB\n", before / 1e6, after / 1e6);
  }
  return absl::OkStatus();
}

}  // namespace isodex::cli
