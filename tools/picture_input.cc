#include "tools/picture_input.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "core/occt/brep_model.h"
#include "indexer/sha256.h"
#include "storage/sqlite_store.h"
#include "tools/model_input.h"
#include "tools/report_html.h"

namespace isodex::cli {
namespace {

absl::StatusOr<Picture> Finish(std::string name, const BrepModel& model, ModelInfo info,
                               Detection detection, const PictureOptions& options) {
  absl::StatusOr<ModelMesh> mesh = TessellateModel(model, options.tessellation);
  if (!mesh.ok()) return mesh.status();
  Picture p;
  p.name = std::move(name);
  p.info = std::move(info);
  p.detection = std::move(detection);
  p.mesh = *std::move(mesh);
  p.scene = BuildScene(p.info, p.detection, p.mesh);
  return p;
}

}  // namespace

absl::StatusOr<Picture> LoadModelPicture(const std::string& path, const PictureOptions& options) {
  absl::StatusOr<SampledModel> sampled = ReadAndSample(path, options.sampling);
  if (!sampled.ok()) return sampled.status();
  const ModelInfo& info = sampled->model.info();
  absl::StatusOr<Detection> detection = DetectSymmetries(sampled->net, info, options.detect);
  if (!detection.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", detection.status().message()));
  detection->timings.read_ms = sampled->read_ms;
  detection->timings.sample_ms = sampled->sample_ms;
  StageTimings& t = detection->timings;
  t.total_ms = t.read_ms + t.sample_ms + t.pair_ms + t.cluster_ms + t.validate_ms;
  return Finish(path, sampled->model, info, *std::move(detection), options);
}

absl::StatusOr<Picture> LoadStoredPicture(const std::string& db, const std::string& part_id,
                                          const PictureOptions& options) {
  SqliteStoreOptions store_options;
  store_options.read_only = true;
  store_options.create = false;
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(db, store_options);
  if (!store.ok()) return store.status();
  absl::StatusOr<PartRecord> record = (*store)->Get(part_id);
  if (!record.ok()) return record.status();
  const PartRecord& r = *record;
  if (r.status == PartStatus::kFailed)
    return absl::FailedPreconditionError(
        absl::StrCat("part '", part_id, "' failed to index: ", r.error));
  std::error_code ec;
  if (!std::filesystem::exists(r.source_path, ec))
    return absl::FailedPreconditionError(absl::StrCat(
        "part '", part_id, "': its source file ", r.source_path,
        " is gone (the mesh is made from the file; re-index the part from its new place)"));
  absl::StatusOr<std::string> sha = Sha256OfFile(r.source_path);
  if (!sha.ok()) return sha.status();
  if (*sha != r.sha256)
    return absl::FailedPreconditionError(absl::StrCat(
        "part '", part_id, "': its source file ", r.source_path,
        " changed since it was indexed (sha256 ", *sha, ", stored ", r.sha256,
        "); re-index it with isodex index"));
  absl::StatusOr<BrepModel> model = BrepModel::Read(r.source_path);
  if (!model.ok()) return model.status();
  if (model->face_count() != static_cast<int>(r.model.faces.size()))
    return absl::FailedPreconditionError(absl::StrCat(
        "part '", part_id, "': ", r.source_path, " now reads as ", model->face_count(),
        " faces, the stored detection has ", r.model.faces.size()));
  return Finish(part_id, *model, r.model, r.detection, options);
}

void AddSimilarOptions(Args& args) {}

nlohmann::json PictureReport(const Picture& picture) {
  nlohmann::json parts = nlohmann::json::array();
  parts.push_back(ReportPartJson(picture.name, picture.info, picture.detection, picture.mesh,
                                 picture.scene));
  return ReportJson(absl::StrCat("isodex report: ", picture.name), std::move(parts));
}

absl::StatusOr<nlohmann::json> BuildReport(const Args& args, const Picture& picture,
                                           bool* usage_error) {
  *usage_error = false;
  return PictureReport(picture);
}

}  // namespace isodex::cli
