#include "eval/part_elements.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxElements = 240;
constexpr double kSameElement = 0.01;  // IsometryGap-like, fraction of the diagonal

double Radians(double deg) { return deg * kPi / 180.0; }

std::string V(const Vec3& v) { return absl::StrFormat("(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z()); }

// The frame the elements are classified and compared in.
struct Frame {
  Vec3 centroid;
  double diagonal;
  double angle_tol;  // radians
  int32_t max_order;

  IsometryParams Classify(const RigidTransform& t) const {
    ClassifyOptions co;
    co.zero_angle = 1e-3;
    co.zero_shift = 5e-3;
    return ClassifyIsometry(t, centroid, diagonal, co);
  }

  // The largest displacement between a and b over the corners of the cube
  // of half-size diagonal / 2 about the centroid, over the diagonal.
  double Gap(const RigidTransform& a, const RigidTransform& b) const {
    double gap = 0.0;
    for (int c = 0; c < 8; ++c) {
      const Vec3 x =
          centroid + 0.5 * diagonal * Vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1);
      gap = std::max(gap, (a.Apply(x) - b.Apply(x)).norm());
    }
    return gap / diagonal;
  }

  // `angle` in (0, pi] moved to the nearest 2 pi k / n within the
  // tolerance, smallest n first; unchanged when none is near.
  double SnapAngle(double angle) const {
    for (int32_t n = 2; n <= max_order; ++n) {
      const double k = std::round(angle * n / (2.0 * kPi));
      if (k >= 1 && std::abs(angle - k * 2.0 * kPi / n) <= angle_tol) return k * 2.0 * kPi / n;
    }
    return angle;
  }

  // `t` rebuilt from its snapped canonical parameters; nullopt for (near)
  // the identity.
  std::optional<RigidTransform> Snap(const RigidTransform& t) const {
    const IsometryParams p = Classify(t);
    switch (p.cls) {
      case IsometryClass::kIdentity:
        return std::nullopt;
      case IsometryClass::kReflection:
        return RigidTransform::Mirror(p.plane_normal, p.plane_point);
      case IsometryClass::kRotation:
        if (p.angle <= angle_tol) return std::nullopt;
        return RigidTransform::Rotation(p.axis_direction, SnapAngle(p.angle), p.axis_point);
      case IsometryClass::kRotoreflection: {
        if (p.angle <= angle_tol) return RigidTransform::Mirror(p.axis_direction, p.axis_point);
        const RigidTransform turn =
            RigidTransform::Rotation(p.axis_direction, SnapAngle(p.angle), p.axis_point);
        return turn.Compose(RigidTransform::Mirror(p.axis_direction, p.axis_point));
      }
      default:
        return Gap(t, RigidTransform()) <= kSameElement ? std::nullopt
                                                        : std::optional<RigidTransform>(t);
    }
  }
};

// The snapped whole-part rotations, mirrors and rotoreflections.
std::vector<RigidTransform> Generators(const Detection& d, const Frame& f,
                                       const PartSymmetryOptions& options) {
  std::vector<RigidTransform> out;
  for (const Symmetry& s : d.symmetries) {
    const IsometryClass c = s.params.cls;
    if (c != IsometryClass::kRotation && c != IsometryClass::kReflection &&
        c != IsometryClass::kRotoreflection)
      continue;
    if (!IsWholePartSymmetry(s, options)) continue;
    if (std::optional<RigidTransform> g = f.Snap(s.transform)) out.push_back(*g);
  }
  return out;
}

// The closure of `generators` (identity left out); closed = false and the
// generators with their pairwise products past kMaxElements.
std::vector<RigidTransform> Closure(const std::vector<RigidTransform>& generators, const Frame& f,
                                    bool* closed) {
  std::vector<RigidTransform> out;
  auto add = [&](const RigidTransform& t) {
    const std::optional<RigidTransform> s = f.Snap(t);
    if (!s) return;
    for (const RigidTransform& e : out)
      if (f.Gap(*s, e) <= kSameElement) return;
    out.push_back(*s);
  };
  for (const RigidTransform& g : generators) add(g);
  for (size_t i = 0; i < out.size() && out.size() <= kMaxElements; ++i)
    for (const RigidTransform& g : generators) add(out[i].Compose(g));
  *closed = out.size() <= kMaxElements;
  if (*closed) return out;
  out.clear();
  for (const RigidTransform& g : generators) add(g);
  for (const RigidTransform& a : generators)
    for (const RigidTransform& b : generators) add(a.Compose(b));
  return out;
}

// The index in `axes` of the axis on the line (point, direction), added
// (with its smallest angle 2 pi in `min_angles`) when new.
size_t AxisFor(std::vector<ElementAxis>& axes, std::vector<double>& min_angles, const Vec3& point,
               const Vec3& direction, const Frame& f, double length_tol) {
  for (size_t i = 0; i < axes.size(); ++i) {
    const ElementAxis& a = axes[i];
    if (std::abs(a.direction.dot(direction)) >= std::cos(f.angle_tol) &&
        (point - a.point).cross(a.direction).norm() <= length_tol)
      return i;
  }
  axes.push_back({direction.normalized(), point, 0, false});
  min_angles.push_back(2.0 * kPi);
  return axes.size() - 1;
}

// Continuous axes: whole-part revolution groups (as WholePartSymmetry).
void AddContinuousAxes(const Detection& d, const Frame& f, const PartSymmetryOptions& options,
                       std::vector<ElementAxis>& axes, std::vector<double>& min_angles) {
  for (const SymmetryGroup& g : d.groups) {
    if (g.type != GroupType::kRevolution) continue;
    bool whole = !g.faces.empty() && g.coverage >= options.min_face_coverage;
    for (int32_t id : g.members)
      for (const Symmetry& s : d.symmetries)
        if (s.id == id && s.coverage >= options.min_coverage) whole = true;
    if (!whole) continue;
    const size_t i = AxisFor(axes, min_angles, g.axis_point, g.axis_direction, f,
                             options.axis_tolerance * f.diagonal);
    axes[i].continuous = true;
  }
}

}  // namespace

PartElements DetectedElements(const Detection& detection, const Vec3& centroid, double diagonal,
                              const PartSymmetryOptions& options) {
  PartElements out;
  if (!(diagonal > 0.0)) return out;
  const Frame f{centroid, diagonal, Radians(options.angle_tolerance_deg), options.max_order};
  const std::vector<RigidTransform> elements =
      Closure(Generators(detection, f, options), f, &out.closed);
  std::vector<double> min_angles;  // parallel to out.axes
  const double length_tol = options.axis_tolerance * diagonal;
  for (const RigidTransform& e : elements) {
    const IsometryParams p = f.Classify(e);
    if (p.cls == IsometryClass::kReflection) {
      out.mirrors.push_back({p.plane_normal.normalized(), p.plane_point});
    } else if (p.cls == IsometryClass::kRotation) {
      const size_t i = AxisFor(out.axes, min_angles, p.axis_point, p.axis_direction, f, length_tol);
      min_angles[i] = std::min(min_angles[i], p.angle);
    }
  }
  for (size_t i = 0; i < out.axes.size(); ++i)
    out.axes[i].order = static_cast<int32_t>(std::lround(2.0 * kPi / min_angles[i]));
  AddContinuousAxes(detection, f, options, out.axes, min_angles);
  for (ElementAxis& a : out.axes)
    if (a.continuous) a.order = 0;
  return out;
}

namespace {

struct LineMatch {
  const Vec3& centroid;
  double cos_tol, sin_tol, length_tol;

  // Distance of x from the line (p, unit d).
  static double ToLine(const Vec3& x, const Vec3& p, const Vec3& d) {
    const Vec3 w = x - p;
    return (w - w.dot(d) * d).norm();
  }
  // The lines (p, d) and (q, e) (unit directions) agree near the centroid.
  bool SameLine(const Vec3& p, const Vec3& d, const Vec3& q, const Vec3& e) const {
    if (std::abs(d.dot(e)) < cos_tol) return false;
    const Vec3 p0 = p + (centroid - p).dot(d) * d;
    const Vec3 q0 = q + (centroid - q).dot(e) * e;
    return ToLine(q0, p, d) <= length_tol && ToLine(p0, q, e) <= length_tol;
  }
  bool SamePlane(const ElementMirror& m, const LabelMirror& l) const {
    return std::abs(m.normal.dot(l.normal)) >= cos_tol &&
           std::abs((m.point - l.point).dot(l.normal)) <= length_tol;
  }
  // The line (p, d) lies in the plane of l.
  bool InPlane(const Vec3& p, const Vec3& d, const LabelMirror& l) const {
    return std::abs(d.dot(l.normal)) <= sin_tol &&
           std::abs((p - l.point).dot(l.normal)) <= length_tol;
  }
};

}  // namespace

namespace {

double AngleDeg(const Vec3& a, const Vec3& b) {
  return std::acos(std::min(1.0, std::abs(a.dot(b)))) * 180.0 / kPi;
}

// " (nearest detected mirror: 0.4 deg, 0.8% of the diagonal)".
std::string NearestMirror(const LabelMirror& l, const PartElements& found, double diagonal) {
  const ElementMirror* best = nullptr;
  for (const ElementMirror& e : found.mirrors)
    if (!best || AngleDeg(e.normal, l.normal) < AngleDeg(best->normal, l.normal)) best = &e;
  if (!best) return " (no detected mirror)";
  return absl::StrFormat(" (nearest detected mirror: %.2f deg, %.2f%% of the diagonal)",
                         AngleDeg(best->normal, l.normal),
                         100.0 * std::abs((best->point - l.point).dot(l.normal)) / diagonal);
}

// " (nearest detected axis: order 2, 0.1 deg, 0.3% of the diagonal)".
std::string NearestAxis(const LabelAxis& l, const PartElements& found, double diagonal) {
  const ElementAxis* best = nullptr;
  for (const ElementAxis& e : found.axes)
    if (!best || AngleDeg(e.direction, l.direction) < AngleDeg(best->direction, l.direction))
      best = &e;
  if (!best) return " (no detected axis)";
  return absl::StrFormat(
      " (nearest detected axis: order %s, %.2f deg, %.2f%% of the diagonal)",
      best->continuous ? "inf" : absl::StrCat(best->order), AngleDeg(best->direction, l.direction),
      100.0 * LineMatch::ToLine(l.point, best->point, best->direction) / diagonal);
}

}  // namespace

LabelRecall MatchLabels(const SymmetryLabels& labels, const PartElements& found,
                        const ElementTolerances& tolerances) {
  const double a = Radians(tolerances.angle_deg);
  const LineMatch m{labels.centroid, std::cos(a), std::sin(a),
                    tolerances.distance * labels.diagonal};
  LabelRecall out;
  for (const LabelMirror& l : labels.mirrors) {
    bool hit = std::any_of(found.mirrors.begin(), found.mirrors.end(),
                           [&](const ElementMirror& e) { return m.SamePlane(e, l); });
    for (const ElementAxis& e : found.axes)
      hit |= e.continuous && m.InPlane(e.point, e.direction, l);
    ++out.mirrors;
    out.mirrors_found += hit;
    if (!hit)
      out.missed.push_back(
          absl::StrCat("mirror normal ", V(l.normal), NearestMirror(l, found, labels.diagonal)));
  }
  for (const LabelAxis& l : labels.axes) {
    const bool hit = std::any_of(found.axes.begin(), found.axes.end(), [&](const ElementAxis& e) {
      return e.continuous == l.continuous && (l.continuous || e.order == l.order) &&
             m.SameLine(e.point, e.direction, l.point, l.direction);
    });
    ++out.axes;
    out.axes_found += hit;
    if (!hit)
      out.missed.push_back(absl::StrCat("axis ", l.continuous ? "inf" : absl::StrCat(l.order),
                                        " direction ", V(l.direction),
                                        NearestAxis(l, found, labels.diagonal)));
  }
  return out;
}

std::vector<WholePartClaim> WholePartClaims(const Detection& detection, const PartSymmetry& summary,
                                            const PartSymmetryOptions& options) {
  std::vector<WholePartClaim> out;
  for (const Symmetry& s : detection.symmetries) {
    if (!IsWholePartSymmetry(s, options)) continue;
    const bool generator = std::find(summary.generators.begin(), summary.generators.end(), s.id) !=
                           summary.generators.end();
    out.push_back({s.id, s.params.cls, s.params.angle * 180.0 / kPi, s.transform, generator});
  }
  return out;
}

}  // namespace isodex
