#include "tools/report_scene.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <set>

#include "absl/strings/str_format.h"
#include "tools/model_input.h"
#include "tools/scene_elements.h"

namespace isodex::cli {
namespace {

// Pairs of a dark and a light shade of one hue (Tableau 20, without grey).
constexpr Rgb kPalette[][2] = {
    {{0x1f, 0x77, 0xb4}, {0xae, 0xc7, 0xe8}},  // blue
    {{0xd6, 0x27, 0x28}, {0xff, 0x98, 0x96}},  // red
    {{0x2c, 0xa0, 0x2c}, {0x98, 0xdf, 0x8a}},  // green
    {{0xff, 0x7f, 0x0e}, {0xff, 0xbb, 0x78}},  // orange
    {{0x94, 0x67, 0xbd}, {0xc5, 0xb0, 0xd5}},  // purple
    {{0x17, 0xbe, 0xcf}, {0x9e, 0xda, 0xe5}},  // cyan
    {{0x8c, 0x56, 0x4b}, {0xc4, 0x9c, 0x94}},  // brown
    {{0xe3, 0x77, 0xc2}, {0xf7, 0xb6, 0xd2}},  // pink
    {{0xbc, 0xbd, 0x22}, {0xdb, 0xdb, 0x8d}},  // olive
};
constexpr int kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);

Rgb Mix(const Rgb& a, const Rgb& b) {
  return {static_cast<uint8_t>((a.r + b.r) / 2), static_cast<uint8_t>((a.g + b.g) / 2),
          static_cast<uint8_t>((a.b + b.b) / 2)};
}

// Area-weighted centroid of the triangles of `faces`; `fallback` if none.
Vec3 Centroid(const ModelMesh& mesh, const std::vector<int32_t>& faces, const Vec3& fallback) {
  Vec3 sum = Vec3::Zero();
  double area = 0;
  for (int32_t f : faces) {
    if (f < 0 || f >= static_cast<int32_t>(mesh.faces.size())) continue;
    const FaceMesh& m = mesh.faces[f];
    for (const auto& t : m.triangles) {
      const Vec3 a = m.positions[t[0]].cast<double>(), b = m.positions[t[1]].cast<double>(),
                 c = m.positions[t[2]].cast<double>();
      const double w = 0.5 * (b - a).cross(c - a).norm();
      sum += w * (a + b + c) / 3.0;
      area += w;
    }
  }
  return area > 0 ? Vec3(sum / area) : fallback;
}

// The sides of symmetry `s` (see SymmetryVisual).
void AssignSides(const Symmetry& s, const ModelMesh& mesh, double diagonal, SymmetryVisual* v) {
  const std::set<int32_t> a(s.patch_a.faces.begin(), s.patch_a.faces.end());
  const std::set<int32_t> b(s.patch_b.faces.begin(), s.patch_b.faces.end());
  enum Side { kNone, kA, kB, kBoth };
  std::map<int32_t, Side> side;
  for (int32_t f : a)
    if (!b.count(f)) side[f] = kA;
  for (int32_t f : b)
    if (!a.count(f)) side[f] = kB;
  std::map<int32_t, Vec3> centroid;
  for (int32_t f : b) centroid[f] = Centroid(mesh, {f}, Vec3::Constant(1e300));
  const double tolerance = 0.02 * diagonal;
  for (int32_t f : a) {
    if (!b.count(f) || side.count(f)) continue;
    const Vec3 image = s.transform.Apply(centroid[f]);
    int32_t g = -1;
    double best = tolerance;
    for (const auto& [h, c] : centroid) {
      const double d = (c - image).norm();
      if (d < best) best = d, g = h;
    }
    if (g < 0 || g == f) {
      side[f] = kBoth;
    } else if (!side.count(g)) {
      side[f] = kA;
      side[g] = kB;
    } else {
      side[f] = side[g] == kA ? kB : side[g] == kB ? kA : kBoth;
    }
  }
  for (const auto& [f, k] : side) {
    if (k == kA) v->faces_a.push_back(f);
    if (k == kB) v->faces_b.push_back(f);
    if (k == kBoth) v->faces_both.push_back(f);
  }
}

const char kBase64Chars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

template <typename T>
void AppendLittleEndian(std::string& out, T v) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  // The host is little-endian on every platform isodex builds for; keep the
  // byte order explicit anyway.
  const uint16_t probe = 1;
  const bool little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
  if (!little) std::reverse(bytes, bytes + sizeof(T));
  out.append(reinterpret_cast<const char*>(bytes), sizeof(T));
}

}  // namespace

std::string Rgb::Hex() const { return absl::StrFormat("#%02x%02x%02x", r, g, b); }

void PaletteColors(int32_t k, Rgb* a, Rgb* b, Rgb* both) {
  k = ((k % kPaletteSize) + kPaletteSize) % kPaletteSize;
  *a = kPalette[k][0];
  *b = kPalette[k][1];
  *both = Mix(*a, *b);
}

std::vector<Vec3> FaceCentroids(const ModelMesh& mesh, const Vec3& fallback) {
  std::vector<Vec3> out;
  out.reserve(mesh.faces.size());
  for (size_t f = 0; f < mesh.faces.size(); ++f)
    out.push_back(Centroid(mesh, {static_cast<int32_t>(f)}, fallback));
  return out;
}

std::string Base64(const void* data, size_t size) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < size; i += 3) {
    const uint32_t v = (p[i] << 16) | (p[i + 1] << 8) | p[i + 2];
    for (int s = 18; s >= 0; s -= 6) out.push_back(kBase64Chars[(v >> s) & 63]);
  }
  if (i < size) {
    uint32_t v = p[i] << 16;
    if (i + 1 < size) v |= p[i + 1] << 8;
    out.push_back(kBase64Chars[(v >> 18) & 63]);
    out.push_back(kBase64Chars[(v >> 12) & 63]);
    out.push_back(i + 1 < size ? kBase64Chars[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

namespace {

// The sides, colours, label and elements of one symmetry.
SymmetryVisual SymmetryVisualOf(const Symmetry& s, const ModelInfo& info, const ModelMesh& mesh) {
  const Box3& box = info.bbox;
  SymmetryVisual v;
  v.id = s.id;
  v.centroid_a = Centroid(mesh, s.patch_a.faces, info.centroid);
  v.centroid_b = Centroid(mesh, s.patch_b.faces, info.centroid);
  AssignSides(s, mesh, info.diagonal > 0 ? info.diagonal : 1.0, &v);
  const IsometryParams& p = s.params;
  const std::string cls(IsometryClassName(p.cls));
  switch (p.cls) {
    case IsometryClass::kReflection:
      v.label = cls;
      v.elements.push_back(PlaneInBox(box, p.plane_point, p.plane_normal));
      break;
    case IsometryClass::kGlideReflection:
      v.label = absl::StrFormat("%s, glide %.4g mm", cls, p.translation.norm());
      v.elements.push_back(PlaneInBox(box, p.plane_point, p.plane_normal));
      v.elements.push_back(Arrow(v.centroid_a, v.centroid_a + p.translation));
      break;
    case IsometryClass::kRotation:
      v.label = cls + " " + RotationLabel(p.angle);
      v.elements.push_back(AxisLine(box, p.axis_point, p.axis_direction, RotationLabel(p.angle)));
      break;
    case IsometryClass::kScrew:
      v.label = absl::StrFormat("%s %s, shift %.4g mm", cls, RotationLabel(p.angle),
                                p.translation.norm());
      v.elements.push_back(AxisLine(box, p.axis_point, p.axis_direction, RotationLabel(p.angle)));
      v.elements.push_back(Arrow(v.centroid_a, v.centroid_a + p.translation));
      break;
    case IsometryClass::kRotoreflection:
      v.label = absl::StrFormat("%s %.4g\u00b0", cls, p.angle * 180.0 / M_PI);
      v.elements.push_back(AxisLine(box, p.axis_point, p.axis_direction,
                                    absl::StrFormat("S %.4g\u00b0", p.angle * 180.0 / M_PI)));
      break;
    case IsometryClass::kTranslation:
      v.label = absl::StrFormat("%s %.4g mm", cls, p.translation.norm());
      v.elements.push_back(Arrow(v.centroid_a, v.centroid_a + p.translation));
      break;
    default:
      v.label = cls;
      break;
  }
  return v;
}

// Paints faces not yet painted, recording the symmetry that painted each.
class Painter {
 public:
  explicit Painter(ReportScene& scene) : scene_(scene), painted_(scene.face_colors.size()) {}
  // `faces` in `color`, owned by `symmetry` (or -1).
  void Paint(const std::vector<int32_t>& faces, const Rgb& color, int32_t symmetry) {
    for (int32_t f : faces) {
      if (f < 0 || f >= static_cast<int32_t>(painted_.size()) || painted_[f]) continue;
      painted_[f] = true;
      scene_.face_symmetry[f] = symmetry;
      scene_.face_colors[f] = color;
    }
  }
  void PaintSides(const SymmetryVisual& v) {
    Paint(v.faces_a, v.color_a, v.id);
    Paint(v.faces_b, v.color_b, v.id);
    Paint(v.faces_both, v.color_both, v.id);
  }

 private:
  ReportScene& scene_;
  std::vector<bool> painted_;
};

// The overview colouring (see ReportScene::face_colors), then the distinct
// colours in first-face order.
void PaintOverview(const Detection& d, ReportScene& scene) {
  const Overview& o = scene.overview;
  Painter painter(scene);
  if (!o.lead.generators.empty()) painter.PaintSides(scene.symmetries[o.lead.generators[0]]);
  for (int32_t k : o.shown) {
    const OverviewItem& item = o.items[k];
    if (item.kind == OverviewItem::Kind::kSymmetry) {
      painter.PaintSides(scene.symmetries[item.index]);
      continue;
    }
    const SymmetryGroup& g = d.groups[item.index];
    if (g.type == GroupType::kMirror && g.members.size() == 1) {
      painter.PaintSides(scene.symmetries[g.members[0]]);
      continue;
    }
    Rgb a, b, both;
    PaletteColors(item.palette, &a, &b, &both);
    for (int32_t m : g.members) {
      const Symmetry& s = d.symmetries[m];
      if (std::find(o.lead.members.begin(), o.lead.members.end(), m) != o.lead.members.end())
        continue;
      painter.Paint(s.patch_a.faces, a, m);
      painter.Paint(s.patch_b.faces, a, m);
    }
    painter.Paint(g.faces, a, -1);
  }
  for (const Rgb& c : scene.face_colors)
    if (std::find(scene.declared_colors.begin(), scene.declared_colors.end(), c) ==
        scene.declared_colors.end())
      scene.declared_colors.push_back(c);
}

// The label and elements of group `index`; `symmetries` are the visuals of
// its members.
GroupVisual GroupVisualOf(const SymmetryGroup& g, int32_t index, const ModelInfo& info,
                          const ModelMesh& mesh, const std::vector<SymmetryVisual>& symmetries) {
  const Box3& box = info.bbox;
  GroupVisual v;
  v.index = index;
  auto member = [&](int32_t m) { return m >= 0 && m < static_cast<int32_t>(symmetries.size()); };
  switch (g.type) {
    case GroupType::kCyclic:
      v.label = absl::StrFormat("cyclic C%d", g.order);
      v.elements.push_back(
          AxisLine(box, g.axis_point, g.axis_direction, absl::StrFormat("C%d", g.order)));
      break;
    case GroupType::kDihedral:
      v.label = absl::StrFormat("dihedral D%d", g.order);
      v.elements.push_back(
          AxisLine(box, g.axis_point, g.axis_direction, absl::StrFormat("D%d", g.order)));
      break;
    case GroupType::kRevolution:
      v.label = "revolution";
      v.elements.push_back(AxisLine(box, g.axis_point, g.axis_direction, "C\u221e"));
      break;
    case GroupType::kExtrusion: {
      v.label = "extrusion";
      const Vec3 dir = g.axis_direction.normalized();
      const Vec3 from = Centroid(mesh, g.faces, info.centroid);
      v.elements.push_back(Arrow(from, from + 0.3 * info.diagonal * dir));
      break;
    }
    case GroupType::kLinearPattern: {
      v.label = absl::StrFormat("linear pattern x%d", g.order);
      Vec3 start = info.centroid;
      if (!g.members.empty() && member(g.members[0])) start = symmetries[g.members[0]].centroid_a;
      for (int i = 0; i + 1 < std::max(g.order, 2); ++i)
        v.elements.push_back(Arrow(start + i * g.step, start + (i + 1) * g.step));
      break;
    }
    case GroupType::kMirror:
      v.label = "mirror";
      for (int32_t m : g.members)
        if (member(m))
          for (const SceneElement& e : symmetries[m].elements)
            if (e.kind == SceneElement::Kind::kPlane) v.elements.push_back(e);
      break;
  }
  if (v.label.empty()) v.label = std::string(GroupTypeName(g.type));
  return v;
}

}  // namespace

namespace {

// The palette entry of each symmetry: the lead's for a whole-part symmetry,
// else that of the first item (by rank) that holds it.
std::vector<int32_t> SymmetryPalette(const Detection& d, const Overview& o) {
  std::vector<int32_t> palette(d.symmetries.size(), -1);
  for (int32_t m : o.lead.members) palette[m] = 0;
  for (const OverviewItem& item : o.items) {
    auto take = [&](int32_t id) {
      if (id >= 0 && id < static_cast<int32_t>(palette.size()) && palette[id] < 0)
        palette[id] = item.palette;
    };
    if (item.kind == OverviewItem::Kind::kSymmetry) {
      take(item.index);
    } else {
      for (int32_t m : d.groups[item.index].members) take(m);
    }
  }
  for (size_t i = 0; i < palette.size(); ++i)
    if (palette[i] < 0) palette[i] = 1 + static_cast<int32_t>(i % 8);
  return palette;
}

nlohmann::json ColorsJson(int32_t palette) {
  Rgb a, b, both;
  PaletteColors(palette, &a, &b, &both);
  return {{"a", a.Hex()}, {"b", b.Hex()}, {"both", both.Hex()}};
}

nlohmann::json ElementsJson(const std::vector<SceneElement>& elements) {
  nlohmann::json e = nlohmann::json::array();
  for (const SceneElement& el : elements) e.push_back(ElementJson(el));
  return e;
}

}  // namespace

ReportScene BuildScene(const ModelInfo& info, const Detection& d, const ModelMesh& mesh,
                       const OverviewOptions& options) {
  ReportScene scene;
  scene.face_colors.assign(info.faces.size(), kNeutralColor);
  scene.face_symmetry.assign(info.faces.size(), -1);
  std::vector<ElementsOf> symmetry_elements, group_elements;
  for (const Symmetry& s : d.symmetries) {
    scene.symmetries.push_back(SymmetryVisualOf(s, info, mesh));
    symmetry_elements.push_back({scene.symmetries.back().label, scene.symmetries.back().elements});
  }
  for (size_t gi = 0; gi < d.groups.size(); ++gi) {
    scene.groups.push_back(
        GroupVisualOf(d.groups[gi], static_cast<int32_t>(gi), info, mesh, scene.symmetries));
    group_elements.push_back({scene.groups.back().label, scene.groups.back().elements});
  }
  scene.overview = BuildOverview(info, d, symmetry_elements, group_elements, options);
  const std::vector<int32_t> palette = SymmetryPalette(d, scene.overview);
  for (SymmetryVisual& v : scene.symmetries)
    PaletteColors(palette[v.id], &v.color_a, &v.color_b, &v.color_both);
  PaintOverview(d, scene);
  return scene;
}

nlohmann::json SceneJson(const ReportScene& scene) {
  nlohmann::json j;
  nlohmann::json faces = nlohmann::json::array();
  for (const Rgb& c : scene.face_colors) faces.push_back(c.Hex());
  j["neutral_color"] = kNeutralColor.Hex();
  j["face_colors"] = faces;
  j["face_symmetry"] = scene.face_symmetry;
  nlohmann::json declared = nlohmann::json::array();
  for (const Rgb& c : scene.declared_colors) declared.push_back(c.Hex());
  j["declared_colors"] = declared;
  nlohmann::json syms = nlohmann::json::array();
  for (const SymmetryVisual& v : scene.symmetries) {
    syms.push_back({{"id", v.id},
                    {"label", v.label},
                    {"colors", {{"a", v.color_a.Hex()}, {"b", v.color_b.Hex()},
                                {"both", v.color_both.Hex()}}},
                    {"faces_a", v.faces_a},
                    {"faces_b", v.faces_b},
                    {"faces_both", v.faces_both},
                    {"centroid_a", Vec3Json(v.centroid_a)},
                    {"centroid_b", Vec3Json(v.centroid_b)},
                    {"elements", ElementsJson(v.elements)}});
  }
  j["symmetries"] = syms;
  nlohmann::json groups = nlohmann::json::array();
  for (const GroupVisual& v : scene.groups)
    groups.push_back({{"index", v.index}, {"label", v.label}, {"elements", ElementsJson(v.elements)}});
  j["groups"] = groups;
  nlohmann::json overview = OverviewJson(scene.overview);
  overview["lead"]["colors"] = ColorsJson(0);
  for (auto& item : overview["items"]) item["colors"] = ColorsJson(item["palette"].get<int32_t>());
  j["overview"] = std::move(overview);
  return j;
}

nlohmann::json MeshJson(const ModelMesh& mesh) {
  std::string positions, normals, indices;
  nlohmann::json faces = nlohmann::json::array();
  uint32_t vbase = 0, ibase = 0;
  for (const FaceMesh& f : mesh.faces) {
    for (const Eigen::Vector3f& p : f.positions)
      for (int k = 0; k < 3; ++k) AppendLittleEndian(positions, p[k]);
    for (const Eigen::Vector3f& n : f.normals)
      for (int k = 0; k < 3; ++k)
        normals.push_back(static_cast<char>(
            static_cast<int8_t>(std::lround(std::clamp(n[k], -1.0f, 1.0f) * 127.0f))));
    for (const auto& t : f.triangles)
      for (uint32_t v : t) AppendLittleEndian(indices, vbase + v);
    const uint32_t nv = static_cast<uint32_t>(f.positions.size());
    const uint32_t ni = static_cast<uint32_t>(3 * f.triangles.size());
    faces.push_back({vbase, nv, ibase, ni});
    vbase += nv;
    ibase += ni;
  }
  return {{"vertices", vbase},
          {"triangles", ibase / 3},
          {"positions", Base64(positions.data(), positions.size())},
          {"normals", Base64(normals.data(), normals.size())},
          {"indices", Base64(indices.data(), indices.size())},
          {"faces", faces}};
}

}  // namespace isodex::cli
