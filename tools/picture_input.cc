#include "tools/picture_input.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "query/similar_search.h"
#include "core/occt/brep_model.h"
#include "core/status_macros.h"
#include "indexer/detect_file.h"
#include "indexer/sha256.h"
#include "storage/sqlite_store.h"
#include "tools/command_status.h"
#include "tools/model_input.h"
#include "tools/report_html.h"
#include "tools/similar_scene.h"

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
  p.scene = BuildScene(p.info, p.detection, p.mesh, options.overview);
  return p;
}

}  // namespace

absl::StatusOr<Picture> LoadModelPicture(const std::string& path, const PictureOptions& options) {
  std::optional<BrepModel> model;
  DetectFileExtras extras;
  extras.model = &model;
  absl::StatusOr<PartRecord> record = DetectFile(path, options.sampling, options.detect, extras);
  if (!record.ok()) return record.status();
  return Finish(path, *model, std::move(record->model), std::move(record->detection), options);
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

void AddSimilarOptions(Args& args) {
  args.Flag("similar",
            "also show the stored parts most similar to PART_ID (needs --db), side by side,\n"
            "                          matched faces in matching colours, mirror matches flagged");
  args.Option("top", "K", "matches shown with --similar", "3");
}

nlohmann::json PictureReport(const Picture& picture) {
  nlohmann::json parts = nlohmann::json::array();
  parts.push_back(ReportPartJson(picture.name, picture.info, picture.detection, picture.mesh,
                                 picture.scene));
  return ReportJson(absl::StrCat("isodex report: ", picture.name), std::move(parts));
}

namespace {

// The parts of the store `db` similar to its part `part_id`.
absl::StatusOr<SimilarResponse> FindSimilarParts(const std::string& db, const std::string& part_id,
                                                 int32_t top) {
  SqliteStoreOptions store_options;
  store_options.read_only = true;
  store_options.create = false;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqliteStore> store,
                          SqliteStore::Open(db, store_options));
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SimilarSearch> search, OpenSimilarSearch(*store, db));
  SimilarQuery query;
  query.part_id = part_id;
  query.top_k = top;
  return search->Find(query, *store);
}

// {"center", "radius", "box"} of the mesh shown with `pose` (candidate
// frame -> the query's frame): the box of its posed vertices.
nlohmann::json ViewJson(const ModelMesh& mesh, const RigidTransform& pose) {
  Box3 box;
  for (const FaceMesh& f : mesh.faces)
    for (const Eigen::Vector3f& p : f.positions) box.Add(pose.Apply(p.cast<double>()));
  if (box.IsEmpty()) box.Add(pose.translation);
  return {{"center", Vec3Json(box.Center())},
          {"radius", 0.5 * box.Diagonal()},
          {"box", BoxJson(box)}};
}

// "#1 b00-mirror  score 0.99  mirror image"
std::string MatchCaption(const SimilarResult& r) {
  return absl::StrFormat("#%d %s  score %.2f%s", r.rank, r.part_id, r.score,
                         r.mirrored ? "  MIRROR IMAGE" : "");
}

// Adds match `r` of `query` to the report: its entry in `matches`, and its
// part (posed beside the query, each matched face in its query face's
// colour) to `parts`; paints the query's matched faces in `query_colors`.
// A match whose part cannot be loaded gets its error and no part.
void AddMatch(const SimilarResult& r, const Picture& query, const FacePoints& query_faces,
              const std::string& db, const PictureOptions& options, nlohmann::json& parts,
              nlohmann::json& matches, std::vector<Rgb>& query_colors) {
  nlohmann::json m = {{"part_id", r.part_id},
                      {"rank", r.rank},
                      {"score", r.score},
                      {"mirrored", r.mirrored},
                      {"class", std::string(IsometryClassName(r.cls))},
                      {"coverage_query", r.coverage_query},
                      {"coverage_candidate", r.coverage_candidate},
                      {"rms_deviation", r.rms_deviation},
                      {"part", nullptr}};
  absl::StatusOr<Picture> candidate = LoadStoredPicture(db, r.part_id, options);
  if (!candidate.ok()) {
    m["error"] = std::string(candidate.status().message());
    m["matched_faces"] = 0;
    matches.push_back(m);
    return;
  }
  const MatchColors colors =
      ColorMatch(r, query_faces, query.info.bbox,
                 FacePointsOf(candidate->mesh, candidate->info.centroid));
  ReportScene scene = candidate->scene;
  scene.face_colors = colors.candidate;
  nlohmann::json qc = nlohmann::json::array();
  for (size_t f = 0; f < colors.query.size(); ++f) {
    qc.push_back(colors.query[f].Hex());
    if (colors.query[f] != kNeutralColor) query_colors[f] = colors.query[f];
  }
  m["query_face_colors"] = qc;
  m["matched_faces"] = colors.matched_faces;
  m["part"] = parts.size();
  const RigidTransform pose = DisplayPose(r, query.info.bbox);
  nlohmann::json part = ReportPartJson(r.part_id, candidate->info, candidate->detection,
                                       candidate->mesh, scene);
  part["caption"] = MatchCaption(r);
  part["pose"] = PoseJson(pose);
  part["view"] = ViewJson(candidate->mesh, pose);
  part["mirrored"] = r.mirrored;
  parts.push_back(std::move(part));
  matches.push_back(std::move(m));
}

}  // namespace

absl::StatusOr<nlohmann::json> BuildReport(const Args& args, const Picture& picture) {
  if (!args.Has("similar")) return PictureReport(picture);
  const std::optional<std::string> db = args.Get("db");
  if (!db) return UsageError("--similar needs a stored part: PART_ID --db FILE");
  absl::StatusOr<int64_t> top = args.GetInt("top", 3, 1, 10);
  absl::StatusOr<double> deflection = args.GetDouble("deflection", 0.002, 1e-5, 0.2);
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError({top.status(), deflection.status()})));
  ISODEX_ASSIGN_OR_RETURN(const SimilarResponse response,
                          FindSimilarParts(*db, picture.name, static_cast<int32_t>(*top)));

  PictureOptions options;
  options.tessellation.relative_deflection = *deflection;
  nlohmann::json parts = nlohmann::json::array();
  parts.push_back(nullptr);  // the query, once its matched faces are known
  nlohmann::json matches = nlohmann::json::array();
  const FacePoints query_faces = FacePointsOf(picture.mesh, picture.info.centroid);
  std::vector<Rgb> query_colors(picture.info.faces.size(), kNeutralColor);
  for (const SimilarResult& r : response.results)
    AddMatch(r, picture, query_faces, *db, options, parts, matches, query_colors);
  ReportScene query_scene = picture.scene;
  query_scene.face_colors = query_colors;
  parts[0] = ReportPartJson(picture.name, picture.info, picture.detection, picture.mesh,
                            query_scene);
  parts[0]["caption"] = absl::StrCat("query ", picture.name);
  nlohmann::json report = ReportJson(
      absl::StrCat("isodex report: ", picture.name, " and its similar parts"), std::move(parts));
  report["similar"] = {{"query", picture.name}, {"matches", matches},
                       {"rank_ms", response.rank_ms}, {"verify_ms", response.verify_ms}};
  return report;
}

}  // namespace isodex::cli
