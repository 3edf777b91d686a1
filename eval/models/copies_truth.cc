#include "eval/models/copies_truth.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

using nlohmann::json;
// Written in the documented field order (nlohmann::json would sort them).
using ordered = nlohmann::ordered_json;

constexpr std::string_view kSchema = "isodex.copies-truth/1";

std::optional<ModelFormat> FormatFromName(std::string_view name) {
  for (ModelFormat f : {ModelFormat::kStep, ModelFormat::kIges, ModelFormat::kBrep})
    if (ModelFormatName(f) == name) return f;
  return std::nullopt;
}

ordered MatrixJson(const RigidTransform& t) {
  ordered m = ordered::array();
  for (int r = 0; r < 3; ++r)
    m.push_back({t.rotation(r, 0), t.rotation(r, 1), t.rotation(r, 2), t.translation(r)});
  return m;
}

absl::Status Bad(std::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("copies truth: ", Sv(what)));
}

// Typed field readers: each fails naming the field.
absl::StatusOr<std::string> StringField(const json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_string()) return Bad(absl::StrCat("missing or bad ", key));
  return j[key].get<std::string>();
}

absl::StatusOr<double> NumberField(const json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return Bad(absl::StrCat("missing or bad ", key));
  return j[key].get<double>();
}

absl::StatusOr<int32_t> IntField(const json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number_integer())
    return Bad(absl::StrCat("missing or bad ", key));
  return j[key].get<int32_t>();
}

absl::StatusOr<ModelFormat> FormatField(const json& j, const char* key) {
  ISODEX_ASSIGN_OR_RETURN(const std::string name, StringField(j, key));
  const std::optional<ModelFormat> f = FormatFromName(name);
  if (!f) return Bad(absl::StrCat("unknown ", key, " \"", name, "\""));
  return *f;
}

absl::StatusOr<RigidTransform> MatrixField(const json& j) {
  if (!j.contains("matrix") || !j["matrix"].is_array() || j["matrix"].size() != 3)
    return Bad("missing or bad matrix (3 rows of 4 numbers)");
  RigidTransform t;
  for (int r = 0; r < 3; ++r) {
    const json& row = j["matrix"][r];
    if (!row.is_array() || row.size() != 4) return Bad("bad matrix row (4 numbers)");
    for (int c = 0; c < 4; ++c)
      if (!row[c].is_number()) return Bad("bad matrix entry");
    for (int c = 0; c < 3; ++c) t.rotation(r, c) = row[c].get<double>();
    t.translation(r) = row[3].get<double>();
  }
  if (!(t.rotation.transpose() * t.rotation).isApprox(Mat3::Identity(), 1e-6))
    return Bad("matrix is not a rigid transform (R^T R != I)");
  return t;
}

absl::StatusOr<CopyCheck> CheckField(const json& j) {
  if (!j.contains("check") || !j["check"].is_object()) return Bad("missing or bad check");
  const json& c = j["check"];
  CopyCheck check;
  ISODEX_ASSIGN_OR_RETURN(check.area_error, NumberField(c, "area_error"));
  ISODEX_ASSIGN_OR_RETURN(check.volume_error, NumberField(c, "volume_error"));
  ISODEX_ASSIGN_OR_RETURN(check.bbox_error, NumberField(c, "bbox_error"));
  ISODEX_ASSIGN_OR_RETURN(check.vertex_error, NumberField(c, "vertex_error"));
  ISODEX_ASSIGN_OR_RETURN(check.vertices, IntField(c, "vertices"));
  return check;
}

absl::StatusOr<ModelCopy> ParseCopy(const json& j) {
  if (!j.is_object()) return Bad("a copy is not an object");
  ModelCopy copy;
  ISODEX_ASSIGN_OR_RETURN(copy.file, StringField(j, "file"));
  ISODEX_ASSIGN_OR_RETURN(const std::string kind, StringField(j, "kind"));
  const std::optional<CopyKind> k = CopyKindFromName(kind);
  if (!k) return Bad(absl::StrCat("unknown kind \"", kind, "\""));
  copy.kind = *k;
  ISODEX_ASSIGN_OR_RETURN(copy.format, FormatField(j, "format"));
  ISODEX_ASSIGN_OR_RETURN(copy.transform, MatrixField(j));
  if (!j.contains("mirrored") || !j["mirrored"].is_boolean()) return Bad("missing or bad mirrored");
  copy.mirrored = j["mirrored"].get<bool>();
  if (copy.mirrored != (copy.transform.rotation.determinant() < 0))
    return Bad(absl::StrCat(copy.file, ": mirrored disagrees with the matrix's determinant"));
  ISODEX_ASSIGN_OR_RETURN(copy.sha256, StringField(j, "sha256"));
  ISODEX_ASSIGN_OR_RETURN(copy.face_count, IntField(j, "face_count"));
  ISODEX_ASSIGN_OR_RETURN(copy.area, NumberField(j, "area"));
  ISODEX_ASSIGN_OR_RETURN(copy.check, CheckField(j));
  return copy;
}

}  // namespace

std::string_view CopyKindName(CopyKind kind) {
  switch (kind) {
    case CopyKind::kMoved: return "moved";
    case CopyKind::kMirrored: return "mirrored";
    case CopyKind::kReexported: return "reexported";
  }
  return "moved";
}

std::optional<CopyKind> CopyKindFromName(std::string_view name) {
  for (CopyKind k : {CopyKind::kMoved, CopyKind::kMirrored, CopyKind::kReexported})
    if (CopyKindName(k) == name) return k;
  return std::nullopt;
}

std::string CopiesTruthJson(const CopiesTruth& truth) {
  ordered copies = ordered::array();
  for (const ModelCopy& c : truth.copies) {
    copies.push_back({{"file", c.file},
                      {"kind", std::string(CopyKindName(c.kind))},
                      {"format", std::string(ModelFormatName(c.format))},
                      {"matrix", MatrixJson(c.transform)},
                      {"mirrored", c.mirrored},
                      {"sha256", c.sha256},
                      {"face_count", c.face_count},
                      {"area", c.area},
                      {"check",
                       ordered{{"area_error", c.check.area_error},
                        {"volume_error", c.check.volume_error},
                        {"bbox_error", c.check.bbox_error},
                        {"vertex_error", c.check.vertex_error},
                        {"vertices", c.check.vertices}}}});
  }
  const ordered j = {{"schema", std::string(kSchema)},
                  {"source", truth.source},
                  {"source_sha256", truth.source_sha256},
                  {"source_format", std::string(ModelFormatName(truth.source_format))},
                  {"seed", truth.seed},
                  {"face_count", truth.face_count},
                  {"area", truth.area},
                  {"diagonal", truth.diagonal},
                  {"copies", copies}};
  return j.dump(2) + "\n";
}

absl::StatusOr<CopiesTruth> ParseCopiesTruthJson(std::string_view text) {
  const json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return Bad("not a JSON object");
  if (j.value("schema", "") != kSchema) return Bad(absl::StrCat("schema is not ", Sv(kSchema)));
  CopiesTruth truth;
  ISODEX_ASSIGN_OR_RETURN(truth.source, StringField(j, "source"));
  ISODEX_ASSIGN_OR_RETURN(truth.source_sha256, StringField(j, "source_sha256"));
  ISODEX_ASSIGN_OR_RETURN(truth.source_format, FormatField(j, "source_format"));
  if (!j.contains("seed") || !j["seed"].is_number_unsigned()) return Bad("missing or bad seed");
  truth.seed = j["seed"].get<uint64_t>();
  ISODEX_ASSIGN_OR_RETURN(truth.face_count, IntField(j, "face_count"));
  ISODEX_ASSIGN_OR_RETURN(truth.area, NumberField(j, "area"));
  ISODEX_ASSIGN_OR_RETURN(truth.diagonal, NumberField(j, "diagonal"));
  if (!(truth.diagonal > 0)) return Bad("diagonal is not positive");
  if (!j.contains("copies") || !j["copies"].is_array()) return Bad("missing or bad copies");
  for (const json& c : j["copies"]) {
    ISODEX_ASSIGN_OR_RETURN(ModelCopy copy, ParseCopy(c));
    truth.copies.push_back(std::move(copy));
  }
  return truth;
}

absl::StatusOr<CopiesTruth> ReadCopiesTruth(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open the copies truth"));
  std::stringstream text;
  text << in.rdbuf();
  absl::StatusOr<CopiesTruth> truth = ParseCopiesTruthJson(text.str());
  if (!truth.ok())
    return absl::Status(truth.status().code(), absl::StrCat(path, ": ", truth.status().message()));
  return truth;
}

std::string CopyFilePath(const std::string& truth_path, const ModelCopy& copy) {
  return (std::filesystem::path(truth_path).parent_path() / copy.file).string();
}

}  // namespace isodex
