#include "tools/scene_elements.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "absl/strings/str_format.h"
#include "tools/model_input.h"

namespace isodex::cli {
namespace {

// Any unit vectors u, v with (u, v, n) orthonormal.
void Basis(const Vec3& n, Vec3* u, Vec3* v) {
  const Vec3 helper = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  *u = n.cross(helper).normalized();
  *v = n.cross(*u).normalized();
}

std::array<Vec3, 8> Corners(const Box3& b) {
  std::array<Vec3, 8> c;
  for (int i = 0; i < 8; ++i)
    c[i] = Vec3(i & 1 ? b.max.x() : b.min.x(), i & 2 ? b.max.y() : b.min.y(),
                i & 4 ? b.max.z() : b.min.z());
  return c;
}

// The points where the plane (point, unit normal n) meets the box's 12
// edges, without repeats.
std::vector<Vec3> EdgeCuts(const Box3& box, const Vec3& point, const Vec3& n, double eps) {
  const std::array<Vec3, 8> c = Corners(box);
  std::vector<Vec3> cuts;
  auto add = [&](const Vec3& p) {
    for (const Vec3& q : cuts)
      if ((q - p).norm() <= eps) return;
    cuts.push_back(p);
  };
  for (int i = 0; i < 8; ++i)
    for (int bit = 1; bit < 8; bit <<= 1) {
      const int j = i | bit;
      if (j == i) continue;
      const double di = (c[i] - point).dot(n), dj = (c[j] - point).dot(n);
      if (std::abs(di) <= eps) add(c[i]);
      if (std::abs(dj) <= eps) add(c[j]);
      if ((di < -eps && dj > eps) || (di > eps && dj < -eps))
        add(c[i] + di / (di - dj) * (c[j] - c[i]));
    }
  return cuts;
}

// The plane of a polygon: its centroid and unit normal; false when it has
// fewer than 3 corners.
bool PolygonPlane(const std::vector<Vec3>& corners, Vec3* point, Vec3* normal) {
  if (corners.size() < 3) return false;
  Vec3 c = Vec3::Zero(), n = Vec3::Zero();
  for (const Vec3& p : corners) c += p;
  c /= static_cast<double>(corners.size());
  for (size_t i = 0; i < corners.size(); ++i)
    n += (corners[i] - c).cross(corners[(i + 1) % corners.size()] - c);
  if (n.norm() == 0) return false;
  *point = c;
  *normal = n.normalized();
  return true;
}

double DistanceToLine(const Vec3& p, const Vec3& a, const Vec3& unit_direction) {
  const Vec3 d = p - a;
  return (d - d.dot(unit_direction) * unit_direction).norm();
}

}  // namespace

Box3 Grown(const Box3& box, double margin) {
  Box3 b = box;
  b.min.array() -= margin;
  b.max.array() += margin;
  return b;
}

SceneElement PlaneInBox(const Box3& box, const Vec3& point, const Vec3& normal,
                        const std::string& label) {
  SceneElement e;
  e.kind = SceneElement::Kind::kPlane;
  e.label = label;
  if (box.IsEmpty() || normal.norm() == 0) return e;
  const Box3 grown = Grown(box, kPlaneMargin * box.Diagonal());
  const Vec3 n = normal.normalized();
  std::vector<Vec3> cuts = EdgeCuts(grown, point, n, 1e-9 * std::max(grown.Diagonal(), 1.0));
  if (cuts.size() < 3) return e;
  // The cut is convex: its corners in angular order about their centroid.
  Vec3 u, v, c = Vec3::Zero();
  Basis(n, &u, &v);
  for (const Vec3& p : cuts) c += p;
  c /= static_cast<double>(cuts.size());
  std::sort(cuts.begin(), cuts.end(), [&](const Vec3& a, const Vec3& b) {
    return std::atan2((a - c).dot(v), (a - c).dot(u)) < std::atan2((b - c).dot(v), (b - c).dot(u));
  });
  e.corners = std::move(cuts);
  return e;
}

namespace {

// The parameters [t0, t1] where point + t d lies in `box`; false when the
// line misses it (slab method).
bool ClipLine(const Box3& box, const Vec3& point, const Vec3& d, double* t0, double* t1) {
  double lo = -1e300, hi = 1e300;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (point[k] < box.min[k] || point[k] > box.max[k]) return false;
      continue;
    }
    double a = (box.min[k] - point[k]) / d[k], b = (box.max[k] - point[k]) / d[k];
    if (a > b) std::swap(a, b);
    lo = std::max(lo, a);
    hi = std::min(hi, b);
  }
  if (lo > hi) return false;
  *t0 = lo;
  *t1 = hi;
  return true;
}

}  // namespace

SceneElement AxisLine(const Box3& box, const Vec3& point, const Vec3& direction,
                      const std::string& label) {
  const Vec3 d = direction.normalized();
  double t0 = 1e300, t1 = -1e300;
  if (!ClipLine(Grown(box, kAxisMargin * box.Diagonal()), point, d, &t0, &t1)) {
    // The axis misses the part: the segment beside it, as long as the
    // box is along the axis, 15% more on each side.
    for (const Vec3& c : Corners(box)) {
      t0 = std::min(t0, (c - point).dot(d));
      t1 = std::max(t1, (c - point).dot(d));
    }
    const double m = 0.15 * std::max(t1 - t0, 1e-9);
    t0 -= m, t1 += m;
  }
  SceneElement e;
  e.kind = SceneElement::Kind::kAxis;
  e.from = point + t0 * d;
  e.to = point + t1 * d;
  e.label = label;
  return e;
}

SceneElement Arrow(const Vec3& from, const Vec3& to, const std::string& label) {
  SceneElement e;
  e.kind = SceneElement::Kind::kArrow;
  e.from = from;
  e.to = to;
  e.label = label;
  return e;
}

namespace {

// n when `angle` is 360/n degrees (2 <= n <= 64), else 0.
int RotationOrder(double angle) {
  if (angle <= 1e-6) return 0;
  const int n = static_cast<int>(std::lround(2 * M_PI / angle));
  return n >= 2 && n <= 64 && std::abs(n * angle - 2 * M_PI) < 0.01 * 2 * M_PI ? n : 0;
}

}  // namespace

std::string RotationLabel(double angle) {
  const double deg = angle * 180.0 / M_PI;
  if (const int n = RotationOrder(angle)) return absl::StrFormat("C%d (%.4g\u00b0)", n, deg);
  return absl::StrFormat("%.4g\u00b0", deg);
}

std::string ShortRotationLabel(double angle) {
  if (const int n = RotationOrder(angle)) return absl::StrFormat("C%d", n);
  return absl::StrFormat("%.4g\u00b0", angle * 180.0 / M_PI);
}

bool SameElement(const SceneElement& a, const SceneElement& b, double length_tol,
                 double angle_deg) {
  if (a.kind != b.kind) return false;
  const double cos_tol = std::cos(angle_deg * M_PI / 180.0);
  switch (a.kind) {
    case SceneElement::Kind::kPlane: {
      Vec3 pa, na, pb, nb;
      if (!PolygonPlane(a.corners, &pa, &na) || !PolygonPlane(b.corners, &pb, &nb)) return false;
      return std::abs(na.dot(nb)) >= cos_tol && std::abs((pb - pa).dot(na)) <= length_tol &&
             std::abs((pa - pb).dot(nb)) <= length_tol;
    }
    case SceneElement::Kind::kAxis: {
      const Vec3 da = (a.to - a.from).normalized(), db = (b.to - b.from).normalized();
      return std::abs(da.dot(db)) >= cos_tol && DistanceToLine(b.from, a.from, da) <= length_tol &&
             DistanceToLine(a.from, b.from, db) <= length_tol;
    }
    case SceneElement::Kind::kArrow:
      return (a.from - b.from).norm() <= length_tol && (a.to - b.to).norm() <= length_tol;
  }
  return false;
}

nlohmann::json ElementJson(const SceneElement& e) {
  nlohmann::json j;
  switch (e.kind) {
    case SceneElement::Kind::kPlane: {
      j["kind"] = "plane";
      nlohmann::json c = nlohmann::json::array();
      for (const Vec3& p : e.corners) c.push_back(Vec3Json(p));
      j["corners"] = c;
      break;
    }
    case SceneElement::Kind::kAxis:
      j["kind"] = "axis";
      j["from"] = Vec3Json(e.from);
      j["to"] = Vec3Json(e.to);
      break;
    case SceneElement::Kind::kArrow:
      j["kind"] = "arrow";
      j["from"] = Vec3Json(e.from);
      j["to"] = Vec3Json(e.to);
      break;
  }
  j["label"] = e.label;
  return j;
}

}  // namespace isodex::cli
