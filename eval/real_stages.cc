#include "eval/real_stages.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "eval/label_model.h"
#include "eval/models/model_copies.h"
#include "eval/symmetry_labels_json.h"
#include "indexer/sha256.h"
#include "tools/output.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

constexpr char kLabelSchema[] = "isodex.evaluate-real-labels/1";

// Stands in for a record: the stages keep their results in files.
absl::StatusOr<PartRecord> AsRecord(const absl::Status& status) {
  if (!status.ok()) return status;
  return PartRecord{};
}

std::optional<std::string> ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

absl::StatusOr<std::vector<StageOutcome>> RunInWorkers(
    size_t count, const std::function<absl::Status(size_t)>& work, const StageOptions& options,
    const StageObserver& observer) {
  std::vector<StageOutcome> out(count);
  WorkerProcesses workers(
      [&work](const std::string& key) { return AsRecord(work(std::stoul(key))); }, options.limits);
  size_t next = 0, done = 0;
  while (done < count) {
    while (next < count && workers.running() < std::max(1, options.workers)) {
      ISODEX_RETURN_IF_ERROR(workers.Start(static_cast<int64_t>(next), std::to_string(next)));
      ++next;
    }
    for (WorkerResult& r : workers.Wait(250)) {
      StageOutcome& o = out[static_cast<size_t>(r.ticket)];
      o.status = r.record.status();
      o.seconds = r.wall_ms / 1000.0;
      ++done;
      if (observer) observer(static_cast<size_t>(r.ticket), o);
    }
  }
  return out;
}

// --- Copies ---

std::string CopiesTruthPath(const CopiesJob& job) {
  return (fs::path(job.out_dir) / (fs::path(job.model).stem().string() + ".copies.json")).string();
}

bool CopiesAreCurrent(const CopiesJob& job, uint64_t seed, bool reexport) {
  const std::string truth_path = CopiesTruthPath(job);
  absl::StatusOr<CopiesTruth> truth = ReadCopiesTruth(truth_path);
  if (!truth.ok() || truth->seed != ModelSeed(seed, job.model)) return false;
  absl::StatusOr<std::string> sha = Sha256OfFile(job.model);
  if (!sha.ok() || *sha != truth->source_sha256 || truth->copies.empty()) return false;
  const bool has_reexport =
      std::any_of(truth->copies.begin(), truth->copies.end(),
                  [](const ModelCopy& c) { return c.kind == CopyKind::kReexported; });
  if (reexport && !has_reexport) return false;
  for (const ModelCopy& c : truth->copies) {
    absl::StatusOr<std::string> copy_sha = Sha256OfFile(CopyFilePath(truth_path, c));
    if (!copy_sha.ok() || *copy_sha != c.sha256) return false;
  }
  return true;
}

absl::StatusOr<std::vector<StageOutcome>> WriteCopiesInWorkers(const std::vector<CopiesJob>& jobs,
                                                               uint64_t seed, bool reexport,
                                                               const StageOptions& options,
                                                               const StageObserver& observer) {
  std::vector<StageOutcome> out(jobs.size());
  std::vector<size_t> todo;
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (!CopiesAreCurrent(jobs[i], seed, reexport)) {
      todo.push_back(i);
      continue;
    }
    out[i].cached = true;
    if (observer) observer(i, out[i]);
  }
  CopyOptions copy_options;
  copy_options.seed = seed;
  copy_options.reexport = reexport;
  auto work = [&](size_t k) -> absl::Status {
    const CopiesJob& job = jobs[todo[k]];
    std::error_code ec;
    fs::create_directories(job.out_dir, ec);
    if (ec) return absl::UnavailableError(absl::StrCat(job.out_dir, ": ", ec.message()));
    return WriteCopiesOfModel(job.model, job.out_dir, copy_options).status();
  };
  ISODEX_ASSIGN_OR_RETURN(
      const std::vector<StageOutcome> ran,
      RunInWorkers(todo.size(), work, options, [&](size_t k, const StageOutcome& o) {
        if (observer) observer(todo[k], o);
      }));
  for (size_t k = 0; k < todo.size(); ++k) out[todo[k]] = ran[k];
  return out;
}

// --- Labels ---

namespace {

nlohmann::json MatrixJson(const RigidTransform& t) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    m.push_back({t.rotation(r, 0), t.rotation(r, 1), t.rotation(r, 2), t.translation(r)});
  return m;
}

absl::StatusOr<RigidTransform> MatrixFromJson(const nlohmann::json& m) {
  RigidTransform t;
  if (!m.is_array() || m.size() != 3)
    return absl::InvalidArgumentError("a matrix is 3 rows of 4 numbers");
  for (int r = 0; r < 3; ++r) {
    if (!m[r].is_array() || m[r].size() != 4)
      return absl::InvalidArgumentError("a matrix is 3 rows of 4 numbers");
    for (int c = 0; c < 4; ++c) {
      if (!m[r][c].is_number()) return absl::InvalidArgumentError("a matrix entry is not a number");
      (c < 3 ? t.rotation(r, c) : t.translation(r)) = m[r][c].get<double>();
    }
  }
  return t;
}

nlohmann::json SettingsJson(const LabelSettings& s) {
  const LabelOptions& o = s.labels;
  return {{"target_points", s.target_points},
          {"min_coverage", o.min_coverage},
          {"distance_tolerance", o.distance_tolerance},
          {"normal_tolerance_deg", o.normal_tolerance_deg},
          {"max_tested_order", o.max_tested_order},
          {"max_order", o.max_order},
          {"refine", o.refine},
          {"seed", o.seed}};
}

bool SameMatrix(const RigidTransform& a, const RigidTransform& b) {
  return (a.rotation - b.rotation).cwiseAbs().maxCoeff() <= 1e-9 &&
         (a.translation - b.translation).cwiseAbs().maxCoeff() <= 1e-9;
}

// The fields of a parsed record's JSON after the labels.
absl::Status ReadMeasured(const nlohmann::json& j, LabelRecord& r) {
  for (const nlohmann::json& m : j.at("measured")) {
    ISODEX_ASSIGN_OR_RETURN(const RigidTransform t, MatrixFromJson(m.at("matrix")));
    r.measured.push_back(t);
    r.coverages.push_back(m.at("coverage").get<double>());
  }
  r.read_ms = j.at("read_ms").get<double>();
  r.sample_ms = j.at("sample_ms").get<double>();
  r.label_ms = j.at("label_ms").get<double>();
  return absl::OkStatus();
}

}  // namespace

std::string LabelRecordJson(const LabelRecord& r) {
  nlohmann::json measured = nlohmann::json::array();
  for (size_t i = 0; i < r.measured.size(); ++i)
    measured.push_back({{"matrix", MatrixJson(r.measured[i])}, {"coverage", r.coverages[i]}});
  const nlohmann::json j = {{"schema", kLabelSchema},
                            {"sha256", r.sha256},
                            {"settings", SettingsJson(r.settings)},
                            {"labels", nlohmann::json::parse(SymmetryLabelsJson(r.labels))},
                            {"measured", measured},
                            {"read_ms", r.read_ms},
                            {"sample_ms", r.sample_ms},
                            {"label_ms", r.label_ms}};
  return j.dump(1) + "\n";
}

absl::StatusOr<LabelRecord> ParseLabelRecordJson(const std::string& text) {
  LabelRecord r;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    if (!j.is_object() || j.value("schema", "") != kLabelSchema)
      return absl::InvalidArgumentError(absl::StrCat("not an ", kLabelSchema, " record"));
    r.sha256 = j.at("sha256").get<std::string>();
    const nlohmann::json& s = j.at("settings");
    r.settings.target_points = s.at("target_points").get<int32_t>();
    LabelOptions& o = r.settings.labels;
    o.min_coverage = s.at("min_coverage").get<double>();
    o.distance_tolerance = s.at("distance_tolerance").get<double>();
    o.normal_tolerance_deg = s.at("normal_tolerance_deg").get<double>();
    o.max_tested_order = s.at("max_tested_order").get<int32_t>();
    o.max_order = s.at("max_order").get<int32_t>();
    o.refine = s.at("refine").get<bool>();
    o.seed = s.at("seed").get<uint64_t>();
    ISODEX_ASSIGN_OR_RETURN(r.labels, ParseSymmetryLabelsJson(j.at("labels").dump()));
    ISODEX_RETURN_IF_ERROR(ReadMeasured(j, r));
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("label record: ", e.what()));
  }
  return r;
}

std::optional<double> RecordedCoverage(const LabelRecord& record, const RigidTransform& t) {
  for (size_t i = 0; i < record.measured.size(); ++i)
    if (SameMatrix(record.measured[i], t)) return record.coverages[i];
  return std::nullopt;
}

std::optional<LabelRecord> CurrentLabelRecord(const LabelJob& job, const LabelSettings& settings) {
  const std::optional<std::string> text = ReadText(job.cache_path);
  if (!text) return std::nullopt;
  absl::StatusOr<LabelRecord> r = ParseLabelRecordJson(*text);
  if (!r.ok() || r->sha256 != job.sha256 || SettingsJson(r->settings) != SettingsJson(settings))
    return std::nullopt;
  for (const RigidTransform& t : job.measure)
    if (!RecordedCoverage(*r, t)) return std::nullopt;
  return *std::move(r);
}

namespace {

// Labels one model and measures its isometries; writes the record.
absl::Status LabelOne(const LabelJob& job, const LabelSettings& settings) {
  LabelModelOptions options;
  options.labels = settings.labels;
  options.target_points = settings.target_points;
  LabelModelStats stats;
  ISODEX_ASSIGN_OR_RETURN(const LabelNet sampled, SampleFileForLabels(job.model, options, &stats));
  LabelRecord r;
  r.sha256 = job.sha256;
  r.settings = settings;
  const auto t0 = std::chrono::steady_clock::now();
  r.labels = LabelSymmetry(sampled.net, sampled.info, settings.labels);
  r.labels.model = job.model;
  r.label_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.measured = job.measure;
  r.coverages = SymmetryCoverages(sampled.net, sampled.info, job.measure, settings.labels);
  r.read_ms = stats.read_ms;
  r.sample_ms = stats.sample_ms;
  std::error_code ec;
  fs::create_directories(fs::path(job.cache_path).parent_path(), ec);
  return cli::WriteText(job.cache_path, LabelRecordJson(r));
}

}  // namespace

absl::StatusOr<std::vector<StageOutcome>> LabelInWorkers(const std::vector<LabelJob>& jobs,
                                                         const LabelSettings& settings,
                                                         const StageOptions& options,
                                                         const StageObserver& observer) {
  std::vector<StageOutcome> out(jobs.size());
  std::vector<size_t> todo;
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (!CurrentLabelRecord(jobs[i], settings)) {
      todo.push_back(i);
      continue;
    }
    out[i].cached = true;
    if (observer) observer(i, out[i]);
  }
  auto work = [&](size_t k) { return LabelOne(jobs[todo[k]], settings); };
  ISODEX_ASSIGN_OR_RETURN(
      const std::vector<StageOutcome> ran,
      RunInWorkers(todo.size(), work, options, [&](size_t k, const StageOutcome& o) {
        if (observer) observer(todo[k], o);
      }));
  for (size_t k = 0; k < todo.size(); ++k) out[todo[k]] = ran[k];
  return out;
}

}  // namespace isodex
