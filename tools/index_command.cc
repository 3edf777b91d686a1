// isodex index: models into the store, in parallel isolated workers.
#include <sys/ioctl.h>
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <optional>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "indexer/indexer.h"
#include "indexer/model_files.h"
#include "indexer/model_work.h"
#include "indexer/progress.h"
#include "storage/index_jobs.h"
#include "storage/open_store.h"
#include "tools/args.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/model_input.h"

namespace isodex::cli {
namespace {

int TerminalWidth(int fd) {
  winsize w{};
  if (::ioctl(fd, TIOCGWINSZ, &w) == 0 && w.ws_col > 20) return w.ws_col;
  return 80;
}

Args IndexArgs(const WorkerLimits& limits) {
  Args args("isodex index",
            "isodex index PATH... --db DB [-j N] [--lease S]\n"
            "       [--part-id relative-path|relative-path-with-extension|stem|MANIFEST.csv]\n"
            "       [--reindex] [--retry-failed] [--timeout-per-model S] [--max-memory-mb M]",
            "Detects the symmetries of every model file (.step/.stp, .iges/.igs, .brep/.brp)\n"
            "under the PATHs (walked recursively) and stores them in the database DB: a\n"
            "SQLite file or a postgresql:// URI (created if missing). Each model runs in its own worker process under a time\n"
            "and memory limit: one that fails, crashes or hangs is stored as failed with\n"
            "its reason. A file already stored with the same content (sha256) and detector\n"
            "version is skipped, so a rerun after an interruption finishes the job. Each\n"
            "part is stored atomically: the database never holds half a part.\n"
            "With --part-id MANIFEST.csv the files are the manifest's rows (part_id,\n"
            "file_path; header optional; relative paths from the manifest's folder) and no\n"
            "PATH is given. Files that give the same part id (a.stp and a.igs) are a\n"
            "collision: the id is stored as failed naming every file, and the batch goes on\n"
            "(--part-id relative-path-with-extension keeps them apart).\n"
            "On PostgreSQL any number of indexers, on any machines, given the same folder or\n"
            "manifest (under their own paths) share the batch: each claims jobs from the\n"
            "database's job table under a lease it renews; a killed indexer's jobs are run\n"
            "again once its lease (--lease) expires, and each returns when the whole batch\n"
            "is done. Progress counts the whole batch.\n"
            "Shows a progress bar on a terminal, one line per model otherwise, then a\n"
            "summary. Exit 0 when the batch ran (failed models included), 1 when it could\n"
            "not (database errors), 2 on bad usage.");
  args.Positional("PATH", "a directory (walked recursively) or a model file");
  args.Option("db", "DB", "the database: SQLite file or postgresql:// URI (created if missing)");
  args.Option("lease", "S",
              "PostgreSQL: seconds a claimed job stays claimed without a heartbeat", "30");
  args.Option("j", "N", "models indexed at once, each in its own process",
              absl::StrCat("the number of cores, ", DefaultWorkerCount()));
  args.Option("part-id", "MODE",
              "relative-path (the path under PATH without extension),\n"
              "                          relative-path-with-extension, stem (the file name\n"
              "                          without extension) or a .csv manifest",
              "relative-path");
  args.Flag("reindex", "index every model again, even unchanged ones");
  args.Flag("retry-failed", "index again the unchanged models stored as failed");
  args.Option("timeout-per-model", "S", "seconds a model may take before it is killed (0: none)",
              absl::StrCat(limits.timeout_s));
  args.Option("max-memory-mb", "M", "address space limit of a worker in MiB (0: none)",
              absl::StrCat(limits.max_memory_mb));
  AddSamplingOptions(args);
  return args;
}

// The options after the files: the indexer's, and the sampling of a model.
struct IndexSettings {
  IndexOptions index;
  SamplingOptions sampling;
};

absl::StatusOr<IndexSettings> GetIndexSettings(const Args& args, const WorkerLimits& limits) {
  absl::StatusOr<int64_t> workers = args.GetInt("j", DefaultWorkerCount(), 1, 1024);
  absl::StatusOr<double> timeout = args.GetDouble("timeout-per-model", limits.timeout_s, 0, 1e9);
  absl::StatusOr<int64_t> memory = args.GetInt("max-memory-mb", limits.max_memory_mb, 0, 1 << 30);
  absl::StatusOr<SamplingOptions> sampling = GetSamplingOptions(args);
  ISODEX_RETURN_IF_ERROR(AsUsageError(
      FirstError({workers.status(), timeout.status(), memory.status(), sampling.status()})));
  IndexSettings settings;
  settings.sampling = *sampling;
  IndexOptions& options = settings.index;
  options.workers = static_cast<int32_t>(*workers);
  options.limits.timeout_s = *timeout;
  options.limits.max_memory_mb = *memory;
  options.reindex = args.Has("reindex");
  options.retry_failed = args.Has("retry-failed");
  options.detector_version = DetectorConfig(ISODEX_DETECTOR_VERSION, *sampling);
  return settings;
}

std::optional<PartIdMode> PartIdModeNamed(const std::string& name) {
  if (name == "relative-path") return PartIdMode::kRelativePath;
  if (name == "relative-path-with-extension") return PartIdMode::kRelativePathWithExtension;
  if (name == "stem") return PartIdMode::kStem;
  return std::nullopt;
}

// The models to index: the manifest's rows, or the files under the PATHs
// (warnings about skipped files on stderr).
absl::StatusOr<std::vector<ModelJob>> ModelJobs(const Args& args) {
  const std::string mode = args.GetOr("part-id", "relative-path");
  absl::StatusOr<std::vector<ModelJob>> jobs;
  std::vector<std::string> warnings;
  if (absl::EndsWithIgnoreCase(mode, ".csv")) {
    if (!args.positional().empty())
      return UsageError("with a manifest (--part-id " + mode +
                        ") the files come from it: give no PATH");
    jobs = ReadManifest(mode);
  } else if (std::optional<PartIdMode> m = PartIdModeNamed(mode)) {
    if (args.positional().empty()) return UsageError("expects at least one PATH");
    jobs = FindModelFiles(args.positional(), *m, &warnings);
  } else {
    return UsageError(
        "--part-id must be relative-path, relative-path-with-extension, stem or a .csv "
        "manifest, got '" + mode + "'");
  }
  for (const std::string& w : warnings) std::cerr << "isodex index: warning: " << w << "\n";
  return jobs;
}

// host:pid, this process in the job table.
std::string IndexerName() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return absl::StrCat(host[0] ? host : "host", ":", ::getpid());
}

}  // namespace

absl::Status RunIndex(int argc, char** argv) {
  const WorkerLimits limits;
  Args args = IndexArgs(limits);
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  const std::optional<std::string> db = args.Get("db");
  if (!db || db->empty()) return UsageError("--db DB is required");
  ISODEX_ASSIGN_OR_RETURN(IndexSettings settings, GetIndexSettings(args, limits));
  absl::StatusOr<double> lease = args.GetDouble("lease", 30, 0.1, 86400);
  ISODEX_RETURN_IF_ERROR(AsUsageError(lease.status()));
  ISODEX_ASSIGN_OR_RETURN(const std::vector<ModelJob> jobs, ModelJobs(args));
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store, OpenPartStore(*db));
  std::unique_ptr<IndexJobs> shared;
  if (IsPostgresUri(*db)) {
    ISODEX_ASSIGN_OR_RETURN(shared, IndexJobs::Open(*db, IndexerName(), *lease));
    settings.index.shared = shared.get();
  }
  // The same detection options as `isodex detect` with these sampling options.
  DetectOptions detect;
  detect.seed = settings.sampling.seed;

  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  std::fprintf(stderr, "isodex index: %zu models, %d workers, into %s%s\n", jobs.size(),
               settings.index.workers, StoreDisplayName(*db).c_str(),
               shared ? absl::StrCat(" (shared batch, indexer ", shared->owner(), ")").c_str()
                      : "");
  ProgressPrinter progress(stderr, terminal, terminal ? TerminalWidth(STDERR_FILENO) : 80);
  absl::StatusOr<IndexSummary> summary = IndexModels(
      jobs, *store, DetectionWork(settings.sampling, detect), settings.index, &progress);
  progress.Finish();
  if (!summary.ok()) return summary.status();
  std::cout << FormatSummary(*summary) << std::flush;
  return absl::OkStatus();
}

}  // namespace isodex::cli
