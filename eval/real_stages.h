// The OpenCASCADE stages of isodex evaluate-real (issue 14), each model in
// its own worker process (indexer/worker_process.h: a model that crashes
// or hangs the kernel fails alone, and the evaluating process never runs
// OpenCASCADE, so it may fork the indexer's workers later): writing the
// copies of a real model (eval/models/model_copies.h) and labelling it
// (eval/label_model.h) while measuring the detector's whole-part
// symmetries with the labels' surface test. Both keep their results in
// files under the evaluation's folder, and a model whose files are
// current is not done again.
#ifndef ISODEX_EVAL_REAL_STAGES_H_
#define ISODEX_EVAL_REAL_STAGES_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/isometry.h"
#include "eval/models/copies_truth.h"
#include "eval/symmetry_labels.h"
#include "indexer/worker_process.h"

namespace isodex {

struct StageOptions {
  int32_t workers = 1;  // worker processes at once, >= 1
  WorkerLimits limits;  // per model
};

// What a stage did with one model.
struct StageOutcome {
  absl::Status status;   // the work's error, or the worker's ("timed out after ...")
  bool cached = false;   // its files were current: nothing ran
  double seconds = 0.0;  // in the worker
};

// Called in the evaluating process after each model (index into the jobs).
using StageObserver = std::function<void(size_t index, const StageOutcome& outcome)>;

// Runs work(i) for every i in [0, count) in worker processes, at most
// options.workers at once. The caller must be single-threaded and must
// not have run OpenCASCADE (WorkerProcesses' rule). Fails only when a
// worker cannot be started.
absl::StatusOr<std::vector<StageOutcome>> RunInWorkers(
    size_t count, const std::function<absl::Status(size_t)>& work, const StageOptions& options,
    const StageObserver& observer = nullptr);

// --- Copies ---

struct CopiesJob {
  std::string model;    // the original's path
  std::string out_dir;  // its copies and <stem>.copies.json go here
};

// <out_dir>/<stem>.copies.json of a job.
std::string CopiesTruthPath(const CopiesJob& job);

// The copies of `job` are current: the truth reads, names the original's
// content (sha256) and model seed (ModelSeed(seed, model)), holds a
// re-exported copy when `reexport` asks for one, and every copy file has
// the sha256 it records.
bool CopiesAreCurrent(const CopiesJob& job, uint64_t seed, bool reexport = true);

// WriteCopiesOfModel for the jobs whose copies are not current (out_dir
// created), in workers; outcomes in job order (cached for the current ones).
// `reexport`: CopyOptions::reexport.
absl::StatusOr<std::vector<StageOutcome>> WriteCopiesInWorkers(
    const std::vector<CopiesJob>& jobs, uint64_t seed, bool reexport, const StageOptions& options,
    const StageObserver& observer = nullptr);

// --- Labels and the coverage of the detector's symmetries ---

struct LabelSettings {
  LabelOptions labels;
  int32_t target_points = 30000;  // LabelModelOptions::target_points
};

// The labels of one model and the coverage, by the labels' surface test,
// of each isometry measured (original -> itself).
struct LabelRecord {
  std::string sha256;  // of the model file
  LabelSettings settings;
  SymmetryLabels labels;
  std::vector<RigidTransform> measured;
  std::vector<double> coverages;  // parallel to measured
  double read_ms = 0.0, sample_ms = 0.0, label_ms = 0.0;
};

// The record as JSON text (schema isodex.evaluate-real-labels/1: the
// labels as isodex.symmetry-labels/1, the settings, the measured matrices
// and coverages) and back. Parse errors are InvalidArgument naming what is
// wrong.
std::string LabelRecordJson(const LabelRecord& record);
absl::StatusOr<LabelRecord> ParseLabelRecordJson(const std::string& text);

// The coverage recorded for `t` (matrices equal within 1e-9), if any.
std::optional<double> RecordedCoverage(const LabelRecord& record, const RigidTransform& t);

struct LabelJob {
  std::string model;       // path
  std::string sha256;      // of its content
  std::string cache_path;  // where its LabelRecord is kept
  std::vector<RigidTransform> measure;
};

// The record at job.cache_path when it is for this content and these
// settings and has every isometry of job.measure; nullopt otherwise.
std::optional<LabelRecord> CurrentLabelRecord(const LabelJob& job, const LabelSettings& settings);

// For each job without a current record: reads and samples the model
// once, labels it, measures job.measure and writes the record (folder
// created), in workers. Outcomes in job order.
absl::StatusOr<std::vector<StageOutcome>> LabelInWorkers(const std::vector<LabelJob>& jobs,
                                                         const LabelSettings& settings,
                                                         const StageOptions& options,
                                                         const StageObserver& observer = nullptr);

}  // namespace isodex

#endif  // ISODEX_EVAL_REAL_STAGES_H_
