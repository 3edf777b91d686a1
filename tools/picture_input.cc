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
#include "storage/sqlite_store.h"
#include "tools/command_status.h"
#include "tools/isolated_model.h"
#include "tools/model_input.h"
#include "tools/report_html.h"

namespace isodex::cli {
namespace {

// The picture of a model read in a worker: its description, detection and
// mesh (the mesh decoded against the model's face count).
Picture Assemble(std::string name, ModelInfo info, Detection detection, ModelMesh mesh) {
  Picture p;
  p.name = std::move(name);
  p.info = std::move(info);
  p.detection = std::move(detection);
  p.mesh = std::move(mesh);
  p.scene = BuildScene(p.info, p.detection, p.mesh);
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
                  std::move(got->second));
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
  return Assemble(part_id, r.model, r.detection, *std::move(mesh));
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

absl::StatusOr<nlohmann::json> BuildReport(const Args& args, const Picture& picture,
                                           const WorkerLimits& limits) {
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
  options.limits = limits;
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
