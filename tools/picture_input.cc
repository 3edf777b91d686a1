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

// Adds match `r` of `query` to the report: its entry in `matches`, and its
// part (each matched patch pair in one colour, on both parts) to `parts`.
// A match whose part cannot be loaded gets its error and no part.
void AddMatch(const SimilarResult& r, const Picture& query, const std::string& db,
              const PictureOptions& options, nlohmann::json& parts, nlohmann::json& matches) {
  nlohmann::json m = {{"part_id", r.part_id},
                      {"rank", r.rank},
                      {"score", r.score},
                      {"mirrored", r.mirrored},
                      {"class", std::string(IsometryClassName(r.cls))},
                      {"coverage_query", r.coverage_query},
                      {"coverage_candidate", r.coverage_candidate},
                      {"rms_deviation", r.rms_deviation},
                      {"part", nullptr}};
  std::vector<Rgb> query_colors(query.info.faces.size(), kNeutralColor);
  absl::StatusOr<Picture> candidate = LoadStoredPicture(db, r.part_id, options);
  if (!candidate.ok()) {
    m["error"] = std::string(candidate.status().message());
    m["matched_faces"] = 0;
    matches.push_back(m);
    return;
  }
  ReportScene scene = candidate->scene;
  scene.face_colors.assign(candidate->info.faces.size(), kNeutralColor);
  int matched = 0;
  for (size_t j = 0; j < r.matches.size(); ++j) {
    Rgb a, b, both;
    SymmetryColors(static_cast<int32_t>(j), &a, &b, &both);
    for (int32_t f : r.matches[j].query_faces)
      if (f >= 0 && f < static_cast<int32_t>(query_colors.size())) query_colors[f] = a;
    for (int32_t f : r.matches[j].candidate_faces)
      if (f >= 0 && f < static_cast<int32_t>(scene.face_colors.size())) {
        if (scene.face_colors[f] == kNeutralColor) ++matched;
        scene.face_colors[f] = a;
      }
  }
  nlohmann::json qc = nlohmann::json::array();
  for (const Rgb& c : query_colors) qc.push_back(c.Hex());
  m["query_face_colors"] = qc;
  m["matched_faces"] = matched;
  m["part"] = parts.size();
  nlohmann::json part = ReportPartJson(r.part_id, candidate->info, candidate->detection,
                                       candidate->mesh, scene);
  part["caption"] = absl::StrFormat("#%d %s  score %.2f%s", r.rank, r.part_id, r.score,
                                    r.mirrored ? "  MIRROR" : "");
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
  parts.push_back(ReportPartJson(picture.name, picture.info, picture.detection, picture.mesh,
                                 picture.scene));
  parts[0]["caption"] = absl::StrCat("query ", picture.name);
  nlohmann::json matches = nlohmann::json::array();
  for (const SimilarResult& r : response.results)
    AddMatch(r, picture, *db, options, parts, matches);
  nlohmann::json report = ReportJson(
      absl::StrCat("isodex report: ", picture.name, " and its similar parts"), std::move(parts));
  report["similar"] = {{"query", picture.name}, {"matches", matches},
                       {"rank_ms", response.rank_ms}, {"verify_ms", response.verify_ms}};
  return report;
}

}  // namespace isodex::cli
