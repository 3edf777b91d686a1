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

}  // namespace

bool IsWholePartSymmetry(const Symmetry& s, const PartSymmetryOptions& options) {
  return s.coverage >= options.min_coverage &&
         FaceOverlap(s.patch_a, s.patch_b) >= options.min_face_overlap;
}

PartSymmetry WholePartSymmetry(const std::vector<Symmetry>& symmetries,
                               const std::vector<SymmetryGroup>& groups,
                               double diagonal, const PartSymmetryOptions& options) {
  PartSymmetry out;
  const double cos_tol = std::cos(options.angle_tolerance_deg * kPi / 180.0);
  const double sin_tol = std::sin(options.angle_tolerance_deg * kPi / 180.0);
  const double angle_tol = options.angle_tolerance_deg * kPi / 180.0;
  const double length_tol = options.axis_tolerance * diagonal;
  auto global = [&](const Symmetry& s) { return IsWholePartSymmetry(s, options); };
  auto coverage_of = [&](int32_t id) {
    for (const Symmetry& s : symmetries)
      if (s.id == id) return s.coverage;
    return 0.0;
  };

  std::vector<Axis> axes;
  auto axis_for = [&](const Vec3& point, const Vec3& direction) -> Axis& {
    for (Axis& a : axes)
      if (std::abs(a.direction.dot(direction)) >= cos_tol &&
          DistanceToLine(point, a.point, a.direction) <= length_tol)
        return a;
    axes.push_back({point, direction.normalized(), {}, {}, {}, false, 0, -1.0});
    return axes.back();
  };
  std::vector<Plane> mirrors;
  std::vector<const Symmetry*> rotoreflections;
  for (const Symmetry& s : symmetries) {
    if (!global(s)) continue;
    const IsometryParams& p = s.params;
    if (p.cls == IsometryClass::kRotation) {
      Axis& a = axis_for(p.axis_point, p.axis_direction);
      a.angles.push_back(p.angle);
      a.rotation_ids.push_back(s.id);
    } else if (p.cls == IsometryClass::kReflection) {
      mirrors.push_back({p.plane_point, p.plane_normal.normalized(), s.id});
    } else if (p.cls == IsometryClass::kRotoreflection) {
      rotoreflections.push_back(&s);
    }
  }
  // Two mirror planes at angle phi compose to a rotation by 2 phi about
  // their common line.
  for (size_t i = 0; i < mirrors.size(); ++i)
    for (size_t j = i + 1; j < mirrors.size(); ++j) {
      const Vec3& n1 = mirrors[i].normal;
      const Vec3& n2 = mirrors[j].normal;
      const Vec3 c = n1.cross(n2);
      if (c.norm() <= sin_tol) continue;
      const Vec3 d = c.normalized();
      Mat3 m;
      m.row(0) = n1.transpose();
      m.row(1) = n2.transpose();
      m.row(2) = d.transpose();
      const Vec3 rhs(n1.dot(mirrors[i].point), n2.dot(mirrors[j].point),
                     d.dot(0.5 * (mirrors[i].point + mirrors[j].point)));
      const Vec3 point = m.colPivHouseholderQr().solve(rhs);
      const double phi = std::acos(std::min(1.0, std::abs(n1.dot(n2))));
      Axis& a = axis_for(point, d);
      a.angles.push_back(2.0 * phi);
      a.rotation_ids.push_back(-1);
      a.mirror_pairs.push_back({mirrors[i].id, mirrors[j].id});
    }
  // Continuous axes: revolution groups with a whole-part member, or whose
  // faces of revolution cover the part.
  for (const SymmetryGroup& g : groups) {
    if (g.type != GroupType::kRevolution) continue;
    bool whole = false;
    for (int32_t id : g.members) whole |= coverage_of(id) >= options.min_coverage;
    const bool whole_faces = !g.faces.empty() && g.coverage >= options.min_face_coverage;
    if (!whole && !whole_faces) continue;
    Axis& a = axis_for(g.axis_point, g.axis_direction);
    a.continuous = true;
    if (whole_faces) a.face_coverage = std::max(a.face_coverage, g.coverage);
    for (int32_t id : g.members)
      if (coverage_of(id) >= options.min_coverage) {
        a.rotation_ids.push_back(id);
        a.angles.push_back(-1.0);  // not used for the order
      }
  }
  // Orders: the smallest n whose multiples of 360/n fit every angle.
  for (Axis& a : axes) {
    if (a.continuous) continue;
    for (int32_t n = 2; n <= options.max_order && a.order == 0; ++n) {
      bool all = true;
      for (double angle : a.angles) {
        if (angle < 0) continue;
        const double k = std::round(angle * n / (2.0 * kPi));
        all &= k >= 1 && std::abs(angle - k * 2.0 * kPi / n) <= angle_tol;
      }
      if (all) a.order = n;
    }
    // Angles of no common order about one whole-part axis: continuous.
    if (a.order == 0 && a.angles.size() >= 3) a.continuous = true;
  }
  auto rank = [](const Axis& a) { return a.continuous ? 1000000 : a.order; };
  const Axis* principal = nullptr;
  for (const Axis& a : axes) {
    if (rank(a) < 2) continue;
    if (!principal || rank(a) > rank(*principal) ||
        (rank(a) == rank(*principal) && a.angles.size() > principal->angles.size()))
      principal = &a;
  }

  auto add_generator = [&](int32_t id) {
    if (id >= 0 && std::find(out.generators.begin(), out.generators.end(), id) ==
                       out.generators.end())
      out.generators.push_back(id);
  };
  double face_coverage = 1.0;  // of a principal axis from faces of revolution
  auto finish = [&]() {
    out.coverage = face_coverage;
    for (int32_t id : out.generators) out.coverage = std::min(out.coverage, coverage_of(id));
  };
  // An inversion: a rotoreflection by 180 degrees.
  const Symmetry* inversion = nullptr;
  for (const Symmetry* s : rotoreflections)
    if (std::abs(s->params.angle - kPi) <= angle_tol) inversion = s;

  if (!principal) {
    if (!mirrors.empty()) {
      out.schoenflies = "C_s";
      add_generator(mirrors[0].id);
    } else if (inversion) {
      out.schoenflies = "C_i";
      add_generator(inversion->id);
    }
    finish();
    return out;
  }
  out.order = principal->continuous ? 0 : principal->order;
  if (principal->face_coverage >= 0.0) face_coverage = principal->face_coverage;
  // Faces of revolution covering the part: every plane through the axis is
  // a mirror (no symmetry id stands for them).
  const bool implied_sigma_v = principal->face_coverage >= 0.0;
  out.axis_point = principal->point;
  out.axis_direction = CanonicalDirection(principal->direction);
  // The principal generator: its rotation of smallest angle, or the mirror
  // pair that implies it.
  {
    double best = 1e9;
    int32_t best_id = -1;
    for (size_t k = 0; k < principal->angles.size(); ++k)
      if (principal->rotation_ids[k] >= 0 && principal->angles[k] < best) {
        best = principal->angles[k];
        best_id = principal->rotation_ids[k];
      }
    if (best_id >= 0) {
      add_generator(best_id);
    } else if (!principal->mirror_pairs.empty()) {
      add_generator(principal->mirror_pairs[0].first);
      add_generator(principal->mirror_pairs[0].second);
    }
  }
  const Vec3& d = principal->direction;
  // Other axes of order >= 3: a polyhedral group.
  int32_t high_other = 0, highest_other = 0;
  for (const Axis& a : axes)
    if (&a != principal && !a.continuous && a.order >= 3 &&
        std::abs(a.direction.dot(d)) < cos_tol) {
      ++high_other;
      highest_other = std::max(highest_other, a.order);
    }
  const Plane* sigma_h = nullptr;
  const Plane* sigma_v = nullptr;
  for (const Plane& m : mirrors) {
    if (std::abs(m.normal.dot(d)) >= cos_tol) {
      if (!sigma_h) sigma_h = &m;
    } else if (std::abs(m.normal.dot(d)) <= sin_tol &&
               std::abs((principal->point - m.point).dot(m.normal)) <= length_tol) {
      if (!sigma_v) sigma_v = &m;
    }
  }
  // Half-turns about axes perpendicular to the principal one that meet it.
  int32_t perpendicular_half_turn = -2;  // -2 none; -1 implied; else id
  Vec3 half_turn_direction = Vec3::Zero();
  for (const Axis& a : axes) {
    if (&a == principal || std::abs(a.direction.dot(d)) > sin_tol) continue;
    if (LineDistance(a.point, a.direction, principal->point, d) > length_tol) continue;
    for (size_t k = 0; k < a.angles.size(); ++k)
      if (std::abs(a.angles[k] - kPi) <= angle_tol) {
        perpendicular_half_turn = a.rotation_ids[k];
        half_turn_direction = a.direction;
        break;
      }
    if (perpendicular_half_turn != -2) break;
  }
  const Symmetry* s2n = nullptr;
  for (const Symmetry* s : rotoreflections)
    if (std::abs(s->params.axis_direction.dot(d)) >= cos_tol &&
        DistanceToLine(s->params.axis_point, principal->point, d) <= length_tol)
      s2n = s;

  const std::string n = principal->continuous ? "inf" : absl::StrCat(principal->order);
  if (high_other > 0 && !principal->continuous) {
    const int32_t top = std::max(principal->order, highest_other);
    const std::string base = top >= 5 ? "I" : top == 4 ? "O" : "T";
    if (!mirrors.empty())
      out.schoenflies = base == "T" ? (inversion ? "T_h" : "T_d") : base + "_h";
    else
      out.schoenflies = base;
    if (!mirrors.empty()) add_generator(mirrors[0].id);
    for (const Axis& a : axes)
      if (&a != principal && a.order >= 3 && !a.rotation_ids.empty()) {
        add_generator(a.rotation_ids[0]);
        break;
      }
  } else if (perpendicular_half_turn != -2 || (principal->continuous && sigma_h)) {
    // A mirror through the principal axis that contains a perpendicular
    // half-turn's axis composes with it to the perpendicular mirror: D_nh.
    const bool sigma_v_contains_half_turn =
        implied_sigma_v ||
        (sigma_v && std::abs(sigma_v->normal.dot(half_turn_direction)) <= sin_tol);
    if (sigma_h) {
      out.schoenflies = absl::StrCat("D_", n, "h");
      add_generator(sigma_h->id);
    } else if (sigma_v_contains_half_turn) {
      out.schoenflies = absl::StrCat("D_", n, "h");
      if (sigma_v) add_generator(sigma_v->id);
    } else if (sigma_v) {
      out.schoenflies = absl::StrCat("D_", n, "d");
      add_generator(sigma_v->id);
    } else {
      out.schoenflies = absl::StrCat("D_", n);
    }
    if (perpendicular_half_turn >= 0 && !sigma_h) add_generator(perpendicular_half_turn);
  } else if (sigma_h) {
    out.schoenflies = absl::StrCat("C_", n, "h");
    add_generator(sigma_h->id);
  } else if (sigma_v || implied_sigma_v) {
    out.schoenflies = absl::StrCat("C_", n, "v");
    if (sigma_v) add_generator(sigma_v->id);
  } else if (s2n && !principal->continuous) {
    out.schoenflies = absl::StrCat("S_", 2 * principal->order);
    add_generator(s2n->id);
  } else {
    out.schoenflies = absl::StrCat("C_", n);
  }
  if (principal->continuous && out.schoenflies == "D_infh") out.schoenflies = "D_inf_h";
  if (out.schoenflies == "C_infv") out.schoenflies = "C_inf_v";
  if (out.schoenflies == "C_infh") out.schoenflies = "C_inf_h";
  if (out.schoenflies == "D_infd") out.schoenflies = "D_inf_h";
  if (out.schoenflies == "D_inf") out.schoenflies = "D_inf_h";
  finish();
  return out;
}

}  // namespace isodex
