#include "core/part_symmetry.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A rotation axis line of the part with the angles seen about it.
struct Axis {
  Vec3 point = Vec3::Zero();
  Vec3 direction = Vec3::UnitZ();
  std::vector<double> angles;           // in (0, pi]
  std::vector<int32_t> rotation_ids;    // rotations about it (parallel to angles
                                        // for those entries; -1 for implied)
  std::vector<std::pair<int32_t, int32_t>> mirror_pairs;  // implied by mirrors
  bool continuous = false;
  int32_t order = 0;  // 0 = not determined (or continuous)
  // Continuous from faces of revolution covering the part (their area
  // fraction; -1 otherwise): every plane through the axis is a mirror.
  double face_coverage = -1.0;
};

struct Plane {
  Vec3 point, normal;
  int32_t id;
};

double DistanceToLine(const Vec3& x, const Vec3& point, const Vec3& direction) {
  return (x - point).cross(direction).norm();
}

// Distance between two lines (directions unit).
double LineDistance(const Vec3& p1, const Vec3& d1, const Vec3& p2, const Vec3& d2) {
  const Vec3 c = d1.cross(d2);
  if (c.norm() < 1e-9) return DistanceToLine(p2, p1, d1);
  return std::abs((p2 - p1).dot(c.normalized()));
}

// |faces(a) & faces(b)| / |faces(a) | faces(b)| (face lists sorted); 1 when
// both are empty.
double FaceOverlap(const Patch& a, const Patch& b) {
  std::vector<int32_t> both, either;
  std::set_intersection(a.faces.begin(), a.faces.end(), b.faces.begin(), b.faces.end(),
                        std::back_inserter(both));
  std::set_union(a.faces.begin(), a.faces.end(), b.faces.begin(), b.faces.end(),
                 std::back_inserter(either));
  return either.empty() ? 1.0 : static_cast<double>(both.size()) / either.size();
}

// The tolerances of PartSymmetryOptions, in radians and model units.
struct Tolerances {
  double cos_tol, sin_tol, angle_tol, length_tol;
};

// The whole-part symmetry elements: rotation axes (with the angles seen
// and implied about each), mirror planes and rotoreflections.
struct Elements {
  std::vector<Axis> axes;
  std::vector<Plane> mirrors;
  std::vector<const Symmetry*> rotoreflections;

  // The axis along (point, direction) within the tolerances, added when new.
  Axis& AxisFor(const Vec3& point, const Vec3& direction,
                const Tolerances& tol) {
    for (Axis& a : axes)
      if (std::abs(a.direction.dot(direction)) >= tol.cos_tol &&
          DistanceToLine(point, a.point, a.direction) <= tol.length_tol)
        return a;
    axes.push_back({point, direction.normalized(), {}, {}, {}, false, 0, -1.0});
    return axes.back();
  }
};

double CoverageOf(const std::vector<Symmetry>& symmetries, int32_t id) {
  for (const Symmetry& s : symmetries)
    if (s.id == id) return s.coverage;
  return 0.0;
}

// The whole-part rotations, mirrors and rotoreflections, by kind.
Elements WholePartElements(const std::vector<Symmetry>& symmetries,
                           const PartSymmetryOptions& options,
                           const Tolerances& tol) {
  Elements e;
  for (const Symmetry& s : symmetries) {
    if (!IsWholePartSymmetry(s, options)) continue;
    const IsometryParams& p = s.params;
    if (p.cls == IsometryClass::kRotation) {
      Axis& a = e.AxisFor(p.axis_point, p.axis_direction, tol);
      a.angles.push_back(p.angle);
      a.rotation_ids.push_back(s.id);
    } else if (p.cls == IsometryClass::kReflection) {
      e.mirrors.push_back({p.plane_point, p.plane_normal.normalized(), s.id});
    } else if (p.cls == IsometryClass::kRotoreflection) {
      e.rotoreflections.push_back(&s);
    }
  }
  return e;
}

// Two mirror planes at angle phi compose to a rotation by 2 phi about
// their common line.
void AddMirrorPairRotations(const Tolerances& tol, Elements* e) {
  const std::vector<Plane>& mirrors = e->mirrors;
  for (size_t i = 0; i < mirrors.size(); ++i)
    for (size_t j = i + 1; j < mirrors.size(); ++j) {
      const Vec3& n1 = mirrors[i].normal;
      const Vec3& n2 = mirrors[j].normal;
      const Vec3 c = n1.cross(n2);
      if (c.norm() <= tol.sin_tol) continue;
      const Vec3 d = c.normalized();
      Mat3 m;
      m.row(0) = n1.transpose();
      m.row(1) = n2.transpose();
      m.row(2) = d.transpose();
      const Vec3 rhs(n1.dot(mirrors[i].point), n2.dot(mirrors[j].point),
                     d.dot(0.5 * (mirrors[i].point + mirrors[j].point)));
      const Vec3 point = m.colPivHouseholderQr().solve(rhs);
      const double phi = std::acos(std::min(1.0, std::abs(n1.dot(n2))));
      Axis& a = e->AxisFor(point, d, tol);
      a.angles.push_back(2.0 * phi);
      a.rotation_ids.push_back(-1);
      a.mirror_pairs.push_back({mirrors[i].id, mirrors[j].id});
    }
}

// Continuous axes: revolution groups with a whole-part member, or whose
// faces of revolution cover the part.
void AddContinuousAxes(const std::vector<Symmetry>& symmetries,
                       const std::vector<SymmetryGroup>& groups,
                       const PartSymmetryOptions& options,
                       const Tolerances& tol, Elements* e) {
  auto coverage_of = [&](int32_t id) { return CoverageOf(symmetries, id); };
  for (const SymmetryGroup& g : groups) {
    if (g.type != GroupType::kRevolution) continue;
    bool whole = false;
    for (int32_t id : g.members) whole |= coverage_of(id) >= options.min_coverage;
    const bool whole_faces = !g.faces.empty() && g.coverage >= options.min_face_coverage;
    if (!whole && !whole_faces) continue;
    Axis& a = e->AxisFor(g.axis_point, g.axis_direction, tol);
    a.continuous = true;
    if (whole_faces) a.face_coverage = std::max(a.face_coverage, g.coverage);
    for (int32_t id : g.members)
      if (coverage_of(id) >= options.min_coverage) {
        a.rotation_ids.push_back(id);
        a.angles.push_back(-1.0);  // not used for the order
      }
  }
}

// Orders: the smallest n whose multiples of 360/n fit every angle.
void DetermineOrders(const PartSymmetryOptions& options, const Tolerances& tol,
                     std::vector<Axis>* axes) {
  for (Axis& a : *axes) {
    if (a.continuous) continue;
    for (int32_t n = 2; n <= options.max_order && a.order == 0; ++n) {
      bool all = true;
      for (double angle : a.angles) {
        if (angle < 0) continue;
        const double k = std::round(angle * n / (2.0 * kPi));
        all &= k >= 1 && std::abs(angle - k * 2.0 * kPi / n) <= tol.angle_tol;
      }
      if (all) a.order = n;
    }
    // Angles of no common order about one whole-part axis: continuous.
    if (a.order == 0 && a.angles.size() >= 3) a.continuous = true;
  }
}

// The axis of highest order (continuous highest), ties to more angles; null
// when no axis has order >= 2.
const Axis* PrincipalAxis(const std::vector<Axis>& axes) {
  auto rank = [](const Axis& a) { return a.continuous ? 1000000 : a.order; };
  const Axis* principal = nullptr;
  for (const Axis& a : axes) {
    if (rank(a) < 2) continue;
    if (!principal || rank(a) > rank(*principal) ||
        (rank(a) == rank(*principal) && a.angles.size() > principal->angles.size()))
      principal = &a;
  }
  return principal;
}

void AddGenerator(int32_t id, PartSymmetry* out) {
  if (id >= 0 && std::find(out->generators.begin(), out->generators.end(), id) ==
                     out->generators.end())
    out->generators.push_back(id);
}

// The principal generator: its rotation of smallest angle, or the mirror
// pair that implies it.
void AddPrincipalGenerator(const Axis& principal, PartSymmetry* out) {
  double best = 1e9;
  int32_t best_id = -1;
  for (size_t k = 0; k < principal.angles.size(); ++k)
    if (principal.rotation_ids[k] >= 0 && principal.angles[k] < best) {
      best = principal.angles[k];
      best_id = principal.rotation_ids[k];
    }
  if (best_id >= 0) {
    AddGenerator(best_id, out);
  } else if (!principal.mirror_pairs.empty()) {
    AddGenerator(principal.mirror_pairs[0].first, out);
    AddGenerator(principal.mirror_pairs[0].second, out);
  }
}

// The elements whose presence names the group, relative to the principal
// axis.
struct AboutPrincipal {
  // Other axes of order >= 3 (a polyhedral group) and their highest order.
  int32_t high_other = 0, highest_other = 0;
  const Plane* sigma_h = nullptr;  // a mirror normal to the axis
  const Plane* sigma_v = nullptr;  // a mirror through the axis
  // A half-turn about an axis perpendicular to the principal one that
  // meets it: -2 none; -1 implied; else its id.
  int32_t perpendicular_half_turn = -2;
  Vec3 half_turn_direction = Vec3::Zero();
  const Symmetry* s2n = nullptr;  // a rotoreflection about the axis
};

AboutPrincipal ElementsAboutPrincipal(const Axis& principal,
                                      const Elements& e,
                                      const Tolerances& tol) {
  const Vec3& d = principal.direction;
  AboutPrincipal about;
  for (const Axis& a : e.axes)
    if (&a != &principal && !a.continuous && a.order >= 3 &&
        std::abs(a.direction.dot(d)) < tol.cos_tol) {
      ++about.high_other;
      about.highest_other = std::max(about.highest_other, a.order);
    }
  for (const Plane& m : e.mirrors) {
    if (std::abs(m.normal.dot(d)) >= tol.cos_tol) {
      if (!about.sigma_h) about.sigma_h = &m;
    } else if (std::abs(m.normal.dot(d)) <= tol.sin_tol &&
               std::abs((principal.point - m.point).dot(m.normal)) <=
                   tol.length_tol) {
      if (!about.sigma_v) about.sigma_v = &m;
    }
  }
  for (const Axis& a : e.axes) {
    if (&a == &principal || std::abs(a.direction.dot(d)) > tol.sin_tol) continue;
    if (LineDistance(a.point, a.direction, principal.point, d) > tol.length_tol)
      continue;
    for (size_t k = 0; k < a.angles.size(); ++k)
      if (std::abs(a.angles[k] - kPi) <= tol.angle_tol) {
        about.perpendicular_half_turn = a.rotation_ids[k];
        about.half_turn_direction = a.direction;
        break;
      }
    if (about.perpendicular_half_turn != -2) break;
  }
  for (const Symmetry* s : e.rotoreflections)
    if (std::abs(s->params.axis_direction.dot(d)) >= tol.cos_tol &&
        DistanceToLine(s->params.axis_point, principal.point, d) <=
            tol.length_tol)
      about.s2n = s;
  return about;
}

// The Schoenflies name of the group about `principal`, and the generators
// beyond the principal one. `implied_sigma_v`: faces of revolution cover
// the part, so every plane through the axis is a mirror.
void NameGroup(const Axis& principal, const Elements& e,
               const AboutPrincipal& about, const Symmetry* inversion,
               bool implied_sigma_v, const Tolerances& tol, PartSymmetry* out) {
  const Plane* sigma_h = about.sigma_h;
  const Plane* sigma_v = about.sigma_v;
  const std::string n = principal.continuous ? "inf" : absl::StrCat(principal.order);
  if (about.high_other > 0 && !principal.continuous) {
    const int32_t top = std::max(principal.order, about.highest_other);
    const std::string base = top >= 5 ? "I" : top == 4 ? "O" : "T";
    if (!e.mirrors.empty())
      out->schoenflies = base == "T" ? (inversion ? "T_h" : "T_d") : base + "_h";
    else
      out->schoenflies = base;
    if (!e.mirrors.empty()) AddGenerator(e.mirrors[0].id, out);
    for (const Axis& a : e.axes)
      if (&a != &principal && a.order >= 3 && !a.rotation_ids.empty()) {
        AddGenerator(a.rotation_ids[0], out);
        break;
      }
  } else if (about.perpendicular_half_turn != -2 ||
             (principal.continuous && sigma_h)) {
    // A mirror through the principal axis that contains a perpendicular
    // half-turn's axis composes with it to the perpendicular mirror: D_nh.
    const bool sigma_v_contains_half_turn =
        implied_sigma_v ||
        (sigma_v &&
         std::abs(sigma_v->normal.dot(about.half_turn_direction)) <= tol.sin_tol);
    if (sigma_h) {
      out->schoenflies = absl::StrCat("D_", n, "h");
      AddGenerator(sigma_h->id, out);
    } else if (sigma_v_contains_half_turn) {
      out->schoenflies = absl::StrCat("D_", n, "h");
      if (sigma_v) AddGenerator(sigma_v->id, out);
    } else if (sigma_v) {
      out->schoenflies = absl::StrCat("D_", n, "d");
      AddGenerator(sigma_v->id, out);
    } else {
      out->schoenflies = absl::StrCat("D_", n);
    }
    if (about.perpendicular_half_turn >= 0 && !sigma_h)
      AddGenerator(about.perpendicular_half_turn, out);
  } else if (sigma_h) {
    out->schoenflies = absl::StrCat("C_", n, "h");
    AddGenerator(sigma_h->id, out);
  } else if (sigma_v || implied_sigma_v) {
    out->schoenflies = absl::StrCat("C_", n, "v");
    if (sigma_v) AddGenerator(sigma_v->id, out);
  } else if (about.s2n && !principal.continuous) {
    out->schoenflies = absl::StrCat("S_", 2 * principal.order);
    AddGenerator(about.s2n->id, out);
  } else {
    out->schoenflies = absl::StrCat("C_", n);
  }
  if (principal.continuous && out->schoenflies == "D_infh") out->schoenflies = "D_inf_h";
  if (out->schoenflies == "C_infv") out->schoenflies = "C_inf_v";
  if (out->schoenflies == "C_infh") out->schoenflies = "C_inf_h";
  if (out->schoenflies == "D_infd") out->schoenflies = "D_inf_h";
  if (out->schoenflies == "D_inf") out->schoenflies = "D_inf_h";
}

// The coverage of the summary: the least of the generators' and, for a
// principal axis from faces of revolution, theirs.
void SetCoverage(const std::vector<Symmetry>& symmetries, double face_coverage,
                 PartSymmetry* out) {
  out->coverage = face_coverage;
  for (int32_t id : out->generators)
    out->coverage = std::min(out->coverage, CoverageOf(symmetries, id));
}

}  // namespace

bool IsWholePartSymmetry(const Symmetry& s, const PartSymmetryOptions& options) {
  return s.coverage >= options.min_coverage &&
         FaceOverlap(s.patch_a, s.patch_b) >= options.min_face_overlap;
}

PartSymmetry WholePartSymmetry(const std::vector<Symmetry>& symmetries,
                               const std::vector<SymmetryGroup>& groups,
                               double diagonal, const PartSymmetryOptions& options) {
  PartSymmetry out;
  const Tolerances tol{std::cos(options.angle_tolerance_deg * kPi / 180.0),
                       std::sin(options.angle_tolerance_deg * kPi / 180.0),
                       options.angle_tolerance_deg * kPi / 180.0,
                       options.axis_tolerance * diagonal};
  Elements e = WholePartElements(symmetries, options, tol);
  AddMirrorPairRotations(tol, &e);
  AddContinuousAxes(symmetries, groups, options, tol, &e);
  DetermineOrders(options, tol, &e.axes);
  const Axis* principal = PrincipalAxis(e.axes);
  // An inversion: a rotoreflection by 180 degrees.
  const Symmetry* inversion = nullptr;
  for (const Symmetry* s : e.rotoreflections)
    if (std::abs(s->params.angle - kPi) <= tol.angle_tol) inversion = s;

  if (!principal) {
    if (!e.mirrors.empty()) {
      out.schoenflies = "C_s";
      AddGenerator(e.mirrors[0].id, &out);
    } else if (inversion) {
      out.schoenflies = "C_i";
      AddGenerator(inversion->id, &out);
    }
    SetCoverage(symmetries, 1.0, &out);
    return out;
  }
  out.order = principal->continuous ? 0 : principal->order;
  // Faces of revolution covering the part: every plane through the axis is
  // a mirror (no symmetry id stands for them).
  const bool implied_sigma_v = principal->face_coverage >= 0.0;
  const double face_coverage = implied_sigma_v ? principal->face_coverage : 1.0;
  out.axis_point = principal->point;
  out.axis_direction = CanonicalDirection(principal->direction);
  AddPrincipalGenerator(*principal, &out);
  const AboutPrincipal about = ElementsAboutPrincipal(*principal, e, tol);
  NameGroup(*principal, e, about, inversion, implied_sigma_v, tol, &out);
  SetCoverage(symmetries, face_coverage, &out);
  return out;
}

}  // namespace isodex
