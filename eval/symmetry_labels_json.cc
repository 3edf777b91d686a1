#include "eval/symmetry_labels_json.h"

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

constexpr char kSchema[] = "isodex.symmetry-labels/1";

nlohmann::json V(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json AxisJson(const LabelAxis& a) {
  return {{"direction", V(a.direction)},
          {"point", V(a.point)},
          {"order", a.order},
          {"continuous", a.continuous},
          {"coverage", a.coverage}};
}

bool ReadVec(const nlohmann::json& j, const char* key, Vec3& out) {
  if (!j.contains(key)) return false;
  const nlohmann::json& v = j[key];
  if (!v.is_array() || v.size() != 3) return false;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number()) return false;
    out[i] = v[i].get<double>();
  }
  return true;
}

bool ReadDirection(const nlohmann::json& j, const char* key, Vec3& out) {
  if (!ReadVec(j, key, out) || !(out.norm() > 0.0)) return false;
  out.normalize();
  return true;
}

bool ReadNumber(const nlohmann::json& j, const char* key, double& out) {
  if (!j.contains(key) || !j[key].is_number()) return false;
  out = j[key].get<double>();
  return true;
}

absl::Status ReadAxes(const nlohmann::json& j, const char* key, std::vector<LabelAxis>& out) {
  if (!j.contains(key) || !j[key].is_array())
    return absl::InvalidArgumentError(absl::StrCat("missing or bad ", key));
  for (const nlohmann::json& a : j[key]) {
    LabelAxis axis;
    if (!a.is_object() || !ReadDirection(a, "direction", axis.direction) ||
        !ReadVec(a, "point", axis.point) || !a.contains("order") ||
        !a["order"].is_number_integer() || !a.contains("continuous") ||
        !a["continuous"].is_boolean() || !ReadNumber(a, "coverage", axis.coverage))
      return absl::InvalidArgumentError(absl::StrCat("bad entry in ", key));
    axis.order = a["order"].get<int32_t>();
    axis.continuous = a["continuous"].get<bool>();
    if (axis.continuous ? axis.order != 0 : axis.order < 2)
      return absl::InvalidArgumentError(absl::StrCat("bad order ", axis.order, " in ", key,
                                                     " (2 or more; 0 exactly when continuous)"));
    out.push_back(axis);
  }
  return absl::OkStatus();
}

}  // namespace

std::string SymmetryLabelsJson(const SymmetryLabels& labels) {
  nlohmann::json mirrors = nlohmann::json::array(), axes = nlohmann::json::array(),
                 roto = nlohmann::json::array();
  for (const LabelMirror& m : labels.mirrors)
    mirrors.push_back({{"normal", V(m.normal)}, {"point", V(m.point)}, {"coverage", m.coverage}});
  for (const LabelAxis& a : labels.axes) axes.push_back(AxisJson(a));
  for (const LabelAxis& a : labels.rotoreflections) roto.push_back(AxisJson(a));
  const nlohmann::json j = {{"schema", kSchema},
                            {"model", labels.model},
                            {"schoenflies", labels.schoenflies},
                            {"centroid", V(labels.centroid)},
                            {"diagonal", labels.diagonal},
                            {"min_coverage", labels.min_coverage},
                            {"distance_tolerance", labels.distance_tolerance},
                            {"samples", labels.samples},
                            {"candidates", labels.candidates},
                            {"inversion", labels.inversion},
                            {"inversion_coverage", labels.inversion_coverage},
                            {"inversion_point", V(labels.inversion_point)},
                            {"mirrors", mirrors},
                            {"axes", axes},
                            {"rotoreflections", roto}};
  return j.dump(1) + "\n";
}

absl::StatusOr<SymmetryLabels> ParseSymmetryLabelsJson(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return absl::InvalidArgumentError("not a JSON object");
  if (!j.contains("schema") || !j["schema"].is_string() || j["schema"] != kSchema)
    return absl::InvalidArgumentError(absl::StrCat("schema is not ", kSchema));
  SymmetryLabels out;
  if (!j.contains("schoenflies") || !j["schoenflies"].is_string() ||
      j["schoenflies"].get<std::string>().empty())
    return absl::InvalidArgumentError("missing or bad schoenflies");
  out.schoenflies = j["schoenflies"].get<std::string>();
  if (j.contains("model")) {
    if (!j["model"].is_string()) return absl::InvalidArgumentError("bad model");
    out.model = j["model"].get<std::string>();
  }
  if (!ReadVec(j, "centroid", out.centroid))
    return absl::InvalidArgumentError("missing or bad centroid");
  if (!ReadNumber(j, "diagonal", out.diagonal) || !(out.diagonal > 0.0))
    return absl::InvalidArgumentError("missing or bad diagonal");
  if (!ReadNumber(j, "min_coverage", out.min_coverage) ||
      !ReadNumber(j, "distance_tolerance", out.distance_tolerance))
    return absl::InvalidArgumentError("missing or bad min_coverage or distance_tolerance");
  for (const char* key : {"samples", "candidates"})
    if (!j.contains(key) || !j[key].is_number_integer())
      return absl::InvalidArgumentError(absl::StrCat("missing or bad ", key));
  out.samples = j["samples"].get<int32_t>();
  out.candidates = j["candidates"].get<int32_t>();
  if (!j.contains("inversion") || !j["inversion"].is_boolean() ||
      !ReadNumber(j, "inversion_coverage", out.inversion_coverage))
    return absl::InvalidArgumentError("missing or bad inversion");
  out.inversion = j["inversion"].get<bool>();
  if (!ReadVec(j, "inversion_point", out.inversion_point))
    return absl::InvalidArgumentError("missing or bad inversion_point");
  if (!j.contains("mirrors") || !j["mirrors"].is_array())
    return absl::InvalidArgumentError("missing or bad mirrors");
  for (const nlohmann::json& m : j["mirrors"]) {
    LabelMirror mirror;
    if (!m.is_object() || !ReadDirection(m, "normal", mirror.normal) ||
        !ReadVec(m, "point", mirror.point) || !ReadNumber(m, "coverage", mirror.coverage))
      return absl::InvalidArgumentError("bad entry in mirrors");
    out.mirrors.push_back(mirror);
  }
  if (absl::Status s = ReadAxes(j, "axes", out.axes); !s.ok()) return s;
  if (absl::Status s = ReadAxes(j, "rotoreflections", out.rotoreflections); !s.ok()) return s;
  return out;
}

}  // namespace isodex
