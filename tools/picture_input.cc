#include "tools/picture_input.h"

#include <cstring>
#include <filesystem>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "query/similar_search.h"
#include "core/occt/brep_model.h"
#include "core/status_macros.h"
#include "indexer/detect_file.h"
#include "indexer/record_wire.h"
#include "indexer/sha256.h"
#include "storage/open_store.h"
#include "tools/command_status.h"
#include "tools/isolated_model.h"
#include "tools/model_input.h"
#include "tools/report_html.h"
#include "tools/similar_scene.h"

namespace isodex::cli {
namespace {

// The picture of a model read in a worker: its description, detection and
// mesh (the mesh decoded against the model's face count).
Picture Assemble(std::string name, ModelInfo info, Detection detection, ModelMesh mesh,
                 const OverviewOptions& overview) {
  Picture p;
  p.name = std::move(name);
  p.info = std::move(info);
  p.detection = std::move(detection);
  p.mesh = std::move(mesh);
  p.scene = BuildScene(p.info, p.detection, p.mesh, overview);
  return p;
}

// The worker's answer for a model file: the record's wire, then the mesh's.
std::string RecordAndMesh(const PartRecord& record, const ModelMesh& mesh) {
  const std::string r = EncodeRecordWire(record);
  const uint64_t n = r.size();
  return std::string(reinterpret_cast<const char*>(&n), sizeof n) + r + EncodeMeshWire(mesh);
}

absl::StatusOr<std::pair<PartRecord, ModelMesh>> DecodeRecordAndMesh(std::string_view bytes) {
  uint64_t n = 0;
  if (bytes.size() < sizeof n) return absl::DataLossError("worker picture truncated");
  std::memcpy(&n, bytes.data(), sizeof n);
  if (n > bytes.size() - sizeof n) return absl::DataLossError("worker picture truncated");
  ISODEX_ASSIGN_OR_RETURN(PartRecord record, DecodeRecordWire(bytes.substr(sizeof n, n)));
  ISODEX_ASSIGN_OR_RETURN(
      ModelMesh mesh,
      DecodeMeshWire(bytes.substr(sizeof n + n), static_cast<int64_t>(record.model.faces.size())));
  return std::make_pair(std::move(record), std::move(mesh));
}

}  // namespace

absl::StatusOr<Picture> LoadModelPicture(const std::string& path, const PictureOptions& options) {
  ISODEX_ASSIGN_OR_RETURN(
      const std::string bytes,
      RunInWorker(
          path,
          [&options](const std::string& p) -> absl::StatusOr<std::string> {
            std::optional<BrepModel> model;
            DetectFileExtras extras;
            extras.model = &model;
            ISODEX_ASSIGN_OR_RETURN(const PartRecord record,
                                    DetectFile(p, options.sampling, options.detect, extras));
            ISODEX_ASSIGN_OR_RETURN(const ModelMesh mesh,
                                    TessellateModel(*model, options.tessellation));
            return RecordAndMesh(record, mesh);
          },
          options.limits));
  absl::StatusOr<std::pair<PartRecord, ModelMesh>> got = DecodeRecordAndMesh(bytes);
  if (!got.ok()) return absl::DataLossError(absl::StrCat(path, ": ", got.status().message()));
  return Assemble(path, std::move(got->first.model), std::move(got->first.detection),
                  std::move(got->second), options.overview);
}

absl::StatusOr<Picture> LoadStoredPicture(const std::string& db, const std::string& part_id,
                                          const PictureOptions& options) {
  OpenStoreOptions store_options;
  store_options.read_only = true;
  store_options.create = false;
  absl::StatusOr<std::unique_ptr<PartStore>> store = OpenPartStore(db, store_options);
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
  const int64_t faces = static_cast<int64_t>(r.model.faces.size());
  // The source file is read again, in a worker, for the mesh only.
  ISODEX_ASSIGN_OR_RETURN(
      const std::string bytes,
      RunInWorker(
          r.source_path,
          [&](const std::string& path) -> absl::StatusOr<std::string> {
            ISODEX_ASSIGN_OR_RETURN(const BrepModel model, ReadModelFile(path));
            if (model.face_count() != faces)
              return absl::FailedPreconditionError(
                  absl::StrCat("part '", part_id, "': ", path, " now reads as ",
                               model.face_count(), " faces, the stored detection has ", faces));
            ISODEX_ASSIGN_OR_RETURN(const ModelMesh mesh,
                                    TessellateModel(model, options.tessellation));
            return EncodeMeshWire(mesh);
          },
          options.limits));
  absl::StatusOr<ModelMesh> mesh = DecodeMeshWire(bytes, faces);
  if (!mesh.ok())
    return absl::DataLossError(absl::StrCat(r.source_path, ": ", mesh.status().message()));
  return Assemble(part_id, r.model, r.detection, *std::move(mesh), options.overview);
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
  OpenStoreOptions store_options;
  store_options.read_only = true;
  store_options.create = false;
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PartStore> store,
                          OpenPartStore(db, store_options));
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

absl::StatusOr<nlohmann::json> BuildReport(const Args& args, const Picture& picture,
                                           const WorkerLimits& limits) {
  if (!args.Has("similar")) return PictureReport(picture);
  const std::optional<std::string> db = args.Get("db");
  if (!db) return UsageError("--similar needs a stored part: PART_ID --db DB");
  absl::StatusOr<int64_t> top = args.GetInt("top", 3, 1, 10);
  absl::StatusOr<double> deflection = args.GetDouble("deflection", 0.002, 1e-5, 0.2);
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError({top.status(), deflection.status()})));
  ISODEX_ASSIGN_OR_RETURN(const SimilarResponse response,
                          FindSimilarParts(*db, picture.name, static_cast<int32_t>(*top)));

  PictureOptions options;
  options.tessellation.relative_deflection = *deflection;
  options.limits = limits;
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
