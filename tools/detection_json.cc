#include "tools/detection_json.h"

#include "core/part_symmetry.h"

#include <cmath>

#include "tools/model_input.h"

namespace isodex::cli {
namespace {

nlohmann::json PatchJson(const Patch& p) {
  return {{"faces", p.faces}, {"area", p.area}, {"points", p.points}};
}

bool HasAxis(IsometryClass c) {
  return c == IsometryClass::kRotation || c == IsometryClass::kScrew ||
         c == IsometryClass::kRotoreflection;
}
bool HasPlane(IsometryClass c) {
  return c == IsometryClass::kReflection || c == IsometryClass::kGlideReflection;
}
bool HasTranslation(IsometryClass c) {
  return c == IsometryClass::kTranslation || c == IsometryClass::kScrew ||
         c == IsometryClass::kGlideReflection;
}

}  // namespace

nlohmann::json MatrixJson(const RigidTransform& t) {
  nlohmann::json m = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    m.push_back({t.rotation(r, 0), t.rotation(r, 1), t.rotation(r, 2), t.translation(r)});
  return m;
}

nlohmann::json DetectionJson(const ModelInfo& info, const Detection& d, bool with_timings) {
  nlohmann::json j;
  j["schema"] = "isodex.detect/1";
  j["model"] = ModelJson(info);
  nlohmann::json symmetries = nlohmann::json::array();
  for (const Symmetry& s : d.symmetries) {
    const IsometryParams& p = s.params;
    nlohmann::json e = {{"id", s.id},
                        {"class", std::string(IsometryClassName(p.cls))},
                        {"matrix", MatrixJson(s.transform)}};
    if (HasAxis(p.cls)) {
      e["axis"] = {{"point", Vec3Json(p.axis_point)}, {"direction", Vec3Json(p.axis_direction)}};
      e["angle_deg"] = p.angle * 180.0 / M_PI;
    }
    if (HasPlane(p.cls))
      e["plane"] = {{"point", Vec3Json(p.plane_point)}, {"normal", Vec3Json(p.plane_normal)}};
    if (HasTranslation(p.cls)) e["translation"] = Vec3Json(p.translation);
    e["patch_a"] = PatchJson(s.patch_a);
    e["patch_b"] = PatchJson(s.patch_b);
    e["support"] = s.support;
    e["rms_deviation"] = s.rms_deviation;
    e["coverage"] = s.coverage;
    symmetries.push_back(e);
  }
  j["symmetries"] = symmetries;
  nlohmann::json groups = nlohmann::json::array();
  for (const SymmetryGroup& g : d.groups) {
    nlohmann::json e = {{"type", std::string(GroupTypeName(g.type))},
                        {"order", g.order},
                        {"members", g.members}};
    if (g.type == GroupType::kCyclic || g.type == GroupType::kDihedral ||
        g.type == GroupType::kRevolution)
      e["axis"] = {{"point", Vec3Json(g.axis_point)}, {"direction", Vec3Json(g.axis_direction)}};
    if (g.type == GroupType::kExtrusion) e["direction"] = Vec3Json(g.axis_direction);
    if (g.type == GroupType::kLinearPattern) e["step"] = Vec3Json(g.step);
    e["faces"] = g.faces;
    e["coverage"] = g.coverage;
    groups.push_back(e);
  }
  j["groups"] = groups;
  // The whole part's point group, from the symmetries and groups (as
  // stored, so show and detect agree).
  const PartSymmetry whole = WholePartSymmetry(d.symmetries, d.groups, info.diagonal);
  nlohmann::json part = {{"schoenflies", whole.schoenflies},
                         {"order", whole.order},
                         {"generators", whole.generators},
                         {"coverage", whole.coverage}};
  if (whole.order != 1)
    part["axis"] = {{"point", Vec3Json(whole.axis_point)},
                    {"direction", Vec3Json(whole.axis_direction)}};
  j["part_symmetry"] = part;
  nlohmann::json classes = nlohmann::json::array();
  for (const ClassClusters& c : d.classes) {
    nlohmann::json clusters = nlohmann::json::array();
    for (const ClusterSummary& s : c.clusters)
      clusters.push_back({{"size", s.size}, {"spread", s.spread}, {"symmetry", s.symmetry}});
    classes.push_back({{"class", std::string(IsometryClassName(c.cls))},
                       {"votes", c.votes},
                       {"noise", c.noise},
                       {"clusters", clusters}});
  }
  j["classes"] = classes;
  j["net"] = {{"points", d.net_points}, {"pairing_points", d.pairing_points},
              {"spacing", d.spacing}, {"seed", d.seed}};
  const StageTimings& t = d.timings;
  auto ms = [&](double v) { return with_timings ? v : 0.0; };
  j["timings_ms"] = {{"read", ms(t.read_ms)},       {"sample", ms(t.sample_ms)},
                     {"pair", ms(t.pair_ms)},       {"cluster", ms(t.cluster_ms)},
                     {"validate", ms(t.validate_ms)}, {"total", ms(t.total_ms)}};
  return j;
}

}  // namespace isodex::cli
