#include "core/symmetry_groups.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <set>

#include "core/isometry.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Line {
  Vec3 point = Vec3::Zero();
  Vec3 direction = Vec3::UnitZ();  // unit
};

double PointLineDistance(const Vec3& x, const Line& l) {
  return (x - l.point).cross(l.direction).norm();
}

Vec3 NearestOnLine(const Line& l, const Vec3& x) {
  return l.point + (x - l.point).dot(l.direction) * l.direction;
}

// The shortest distance between two lines (parallel ones included).
double LineLineDistance(const Line& a, const Line& b) {
  const Vec3 n = a.direction.cross(b.direction);
  const double s = n.norm();
  if (s < 1e-9) return PointLineDistance(b.point, a);
  return std::abs((b.point - a.point).dot(n)) / s;
}

// Tolerances resolved into the quantities compared.
struct Tolerances {
  double angle = 0.0;        // radians
  double cos_parallel = 1.0;  // |d.d'| at least this: parallel
  double sin_perpendicular = 0.0;  // |d.d'| at most this: perpendicular
  double distance = 0.0;     // model units
};

bool SameLine(const Line& a, const Line& b, const Tolerances& tol) {
  if (std::abs(a.direction.dot(b.direction)) < tol.cos_parallel) return false;
  return 0.5 * (PointLineDistance(a.point, b) + PointLineDistance(b.point, a)) <=
         tol.distance;
}

struct Rotation {
  int32_t id = 0;
  double angle = 0.0;  // canonical, [0, pi]
  double coverage = 0.0;
};

// The members of one rotation set that fit C_n best (see FindSymmetryGroups).
struct OrderFit {
  int32_t n = 0;  // 0: none
  std::vector<size_t> fitting;  // indices into the rotations
};

OrderFit BestOrder(const std::vector<Rotation>& rotations,
                   const Tolerances& tol, const GroupOptions& options) {
  OrderFit best;
  for (int32_t n = 2; n <= options.max_order; ++n) {
    const double step = 2.0 * kPi / n;
    std::vector<size_t> fitting;
    std::set<int64_t> multiples;  // folded: k and n - k are the same rotation
    for (size_t i = 0; i < rotations.size(); ++i) {
      const int64_t k = std::llround(rotations[i].angle / step);
      if (k < 1 || std::abs(rotations[i].angle - k * step) > tol.angle)
        continue;
      fitting.push_back(i);
      multiples.insert(std::min<int64_t>(k, n - k));
    }
    const int64_t needed = std::max<int64_t>(
        1, static_cast<int64_t>(
               std::ceil(options.min_member_fraction * (n / 2) - 1e-9)));
    if (static_cast<int64_t>(multiples.size()) < needed) continue;
    if (fitting.size() > best.fitting.size()) best = {n, std::move(fitting)};
  }
  return best;
}

// Smallest and largest coverage of a set of members.
struct CoverageRange {
  double min = 1e300;
  double max = -1e300;
  void Add(double c) {
    min = std::min(min, c);
    max = std::max(max, c);
  }
};

struct CyclicCandidate {
  Line axis;
  int32_t order = 0;
  std::vector<int32_t> members;  // ids, sorted
  CoverageRange coverage;
  bool absorbed = false;  // reported inside a dihedral or revolution group
};

// A continuous family: rotations about one axis by angles of no common
// order (revolution), or translations along one direction by lengths of no
// common step (extrusion).
struct Family {
  Line axis;  // extrusion: only the direction is meaningful
  std::vector<int32_t> members;
  double coverage = 0.0;  // the largest of the unexplained members'
  // Found from the faces' own invariance (FaceInfo): the faces and their
  // area fraction; empty / -1 for a family of symmetries only.
  std::vector<int32_t> faces;
  double face_coverage = -1.0;
  // What absorption limits compare with: the larger of the two.
  double Extent() const { return std::max(coverage, face_coverage); }
};

// Continuous families of faces (see FaceInfo): the revolution faces about
// one axis line, and the prism faces along one direction (reported only
// when one of them is not planar: every box has prism faces).
struct FaceFamilies {
  std::vector<Family> revolutions;
  std::vector<Family> extrusions;
};

FaceFamilies FamiliesOfFaces(const ModelInfo& info) {
  FaceFamilies out;
  if (!(info.area > 0.0)) return out;
  // The B-rep's own precision, not the symmetries' tolerances.
  const double cos_parallel = std::cos(1e-3);
  const double length = std::max(1e-6, 1e-5 * info.diagonal);
  std::vector<double> revolution_area, extrusion_area;
  std::vector<uint8_t> curved;
  for (const FaceInfo& f : info.faces) {
    if (f.revolution_face) {
      const Line axis{f.axis_point, f.axis_direction.normalized()};
      size_t k = 0;
      for (; k < out.revolutions.size(); ++k) {
        const Line& a = out.revolutions[k].axis;
        if (std::abs(a.direction.dot(axis.direction)) >= cos_parallel &&
            PointLineDistance(axis.point, a) <= length)
          break;
      }
      if (k == out.revolutions.size()) {
        out.revolutions.push_back({});
        out.revolutions.back().axis = axis;
        revolution_area.push_back(0.0);
      }
      out.revolutions[k].faces.push_back(f.index);
      revolution_area[k] += f.area;
    }
    for (const Vec3& d0 : f.prism_directions) {
      const Vec3 d = d0.normalized();
      size_t k = 0;
      for (; k < out.extrusions.size(); ++k)
        if (std::abs(out.extrusions[k].axis.direction.dot(d)) >= cos_parallel) break;
      if (k == out.extrusions.size()) {
        out.extrusions.push_back({});
        out.extrusions.back().axis.direction = d;
        extrusion_area.push_back(0.0);
        curved.push_back(0);
      }
      out.extrusions[k].faces.push_back(f.index);
      extrusion_area[k] += f.area;
      if (f.surface != SurfaceType::kPlane) curved[k] = 1;
    }
  }
  for (size_t k = 0; k < out.revolutions.size(); ++k) {
    out.revolutions[k].face_coverage = std::min(1.0, revolution_area[k] / info.area);
    out.revolutions[k].coverage = -1e300;
  }
  std::vector<Family> extrusions;
  for (size_t k = 0; k < out.extrusions.size(); ++k) {
    if (!curved[k]) continue;
    out.extrusions[k].face_coverage = std::min(1.0, extrusion_area[k] / info.area);
    out.extrusions[k].coverage = -1e300;
    extrusions.push_back(std::move(out.extrusions[k]));
  }
  out.extrusions = std::move(extrusions);
  for (std::vector<Family>* part : {&out.revolutions, &out.extrusions})
    for (Family& f : *part) std::sort(f.faces.begin(), f.faces.end());
  return out;
}

struct RotationGroups {
  std::vector<CyclicCandidate> cyclic;
  std::vector<Family> revolutions;
};

// The rotations of `rotations` that fit no common order, after taking out
// greedily the orders that explain most; `found` receives those orders'
// cyclic groups (axis unset).
std::vector<Rotation> Unexplained(std::vector<Rotation> rotations,
                                  const Tolerances& tol,
                                  const GroupOptions& options,
                                  std::vector<CyclicCandidate>* found) {
  while (!rotations.empty()) {
    const OrderFit fit = BestOrder(rotations, tol, options);
    if (fit.n == 0) break;
    CyclicCandidate g;
    g.order = fit.n;
    std::vector<uint8_t> used(rotations.size(), 0);
    for (size_t i : fit.fitting) {
      g.members.push_back(rotations[i].id);
      g.coverage.Add(rotations[i].coverage);
      used[i] = 1;
    }
    std::sort(g.members.begin(), g.members.end());
    found->push_back(std::move(g));
    std::vector<Rotation> rest;
    for (size_t i = 0; i < rotations.size(); ++i)
      if (!used[i]) rest.push_back(rotations[i]);
    rotations = std::move(rest);
  }
  return rotations;
}

// Cyclic groups and revolutions, axis by axis (the first member's line
// stands for the axis). Rotoreflections about an axis (through their fixed
// point) are evidence for a revolution too: two of them compose to a
// rotation by the sum of their angles.
RotationGroups GroupRotations(const std::vector<Symmetry>& symmetries,
                              const Tolerances& tol,
                              const GroupOptions& options,
                              std::vector<Family> face_revolutions) {
  struct Bucket {
    Line axis;
    std::vector<Rotation> rotations;
    std::vector<Rotation> rotoreflections;
  };
  std::vector<Bucket> buckets;
  for (const Symmetry& s : symmetries) {
    const bool rotation = s.params.cls == IsometryClass::kRotation;
    if (!rotation && s.params.cls != IsometryClass::kRotoreflection) continue;
    const Line axis{s.params.axis_point, s.params.axis_direction.normalized()};
    auto it = std::find_if(buckets.begin(), buckets.end(), [&](const Bucket& b) {
      return SameLine(b.axis, axis, tol);
    });
    if (it == buckets.end()) {
      buckets.push_back({axis, {}, {}});
      it = buckets.end() - 1;
    }
    (rotation ? it->rotations : it->rotoreflections)
        .push_back({s.id, s.params.angle, s.coverage});
  }
  RotationGroups out;
  std::vector<uint8_t> face_used(face_revolutions.size(), 0);
  for (Bucket& b : buckets) {
    std::vector<CyclicCandidate> found, ignored;
    const std::vector<Rotation> remaining =
        Unexplained(b.rotations, tol, options, &found);
    for (CyclicCandidate& g : found) g.axis = b.axis;
    const std::vector<Rotation> reflective =
        Unexplained(b.rotoreflections, tol, options, &ignored);
    size_t face_family = face_revolutions.size();
    for (size_t k = 0; k < face_revolutions.size(); ++k)
      if (!face_used[k] && SameLine(face_revolutions[k].axis, b.axis, tol)) face_family = k;
    const bool evidence = static_cast<int32_t>(remaining.size() + reflective.size()) >=
                          options.min_continuous_members;
    if (!evidence && face_family == face_revolutions.size()) {
      out.cyclic.insert(out.cyclic.end(), found.begin(), found.end());
      continue;
    }
    // A revolution (of symmetries, of faces or both). Its cyclic groups
    // join it only when it is the whole part's; others stand apart (a
    // flange: C_6 of its bolt holes about the axis of its round faces).
    // (Its rotoreflections join it below, with the other absorbed classes.)
    Family f;
    if (face_family < face_revolutions.size()) {
      f = std::move(face_revolutions[face_family]);
      face_used[face_family] = 1;
    } else {
      f.axis = b.axis;
    }
    f.coverage = -1e300;
    for (const std::vector<Rotation>* part : {&remaining, &reflective})
      for (const Rotation& r : *part) f.coverage = std::max(f.coverage, r.coverage);
    for (const Rotation& r : remaining) f.members.push_back(r.id);
    // A cyclic group joins it when the revolution is the whole part's, or
    // when it fits rotations of that revolution by chance (no more
    // coverage than the rotations of no common order).
    const bool whole = f.Extent() >= options.whole_part_coverage;
    for (CyclicCandidate& g : found) {
      const bool chance = evidence && g.coverage.min <= f.coverage + options.coverage_slack;
      if (!chance && (!whole || g.coverage.min > f.Extent() + options.coverage_slack)) {
        out.cyclic.push_back(std::move(g));
      } else {
        f.members.insert(f.members.end(), g.members.begin(), g.members.end());
      }
    }
    out.revolutions.push_back(std::move(f));
  }
  for (size_t k = 0; k < face_revolutions.size(); ++k)
    if (!face_used[k]) out.revolutions.push_back(std::move(face_revolutions[k]));
  return out;
}

struct Patterns {
  std::vector<SymmetryGroup> linear;
  std::vector<Family> extrusions;
};

Patterns GroupTranslations(const std::vector<Symmetry>& symmetries,
                           const Tolerances& tol,
                           const GroupOptions& options,
                           std::vector<Family> face_extrusions) {
  struct Translation {
    int32_t id = 0;
    Vec3 direction;  // unit
    double length = 0.0;
    double coverage = 0.0;
  };
  std::vector<std::vector<Translation>> buckets;
  for (const Symmetry& s : symmetries) {
    if (s.params.cls != IsometryClass::kTranslation) continue;
    const double length = s.params.translation.norm();
    if (length <= 0.0) continue;
    const Translation t{s.id, s.params.translation / length, length,
                        s.coverage};
    auto it = std::find_if(buckets.begin(), buckets.end(), [&](const auto& b) {
      return std::abs(b[0].direction.dot(t.direction)) >= tol.cos_parallel;
    });
    if (it == buckets.end()) {
      buckets.push_back({t});
    } else {
      it->push_back(t);
    }
  }
  Patterns out;
  std::vector<uint8_t> face_used(face_extrusions.size(), 0);
  for (std::vector<Translation>& remaining : buckets) {
    const Vec3 direction = remaining[0].direction;
    size_t face_family = face_extrusions.size();
    for (size_t k = 0; k < face_extrusions.size(); ++k)
      if (!face_used[k] &&
          std::abs(face_extrusions[k].axis.direction.dot(direction)) >= tol.cos_parallel)
        face_family = k;
    std::stable_sort(remaining.begin(), remaining.end(),
                     [](const Translation& a, const Translation& b) {
                       return a.length < b.length;
                     });
    std::vector<SymmetryGroup> found;
    std::vector<CoverageRange> coverage;
    while (!remaining.empty()) {
      // The shortest is the step; its integer multiples join it.
      const Translation step = remaining[0];
      SymmetryGroup g;
      g.type = GroupType::kLinearPattern;
      g.step = step.length * CanonicalDirection(step.direction);
      CoverageRange range;
      int64_t largest = 0;
      std::vector<Translation> rest;
      for (const Translation& t : remaining) {
        const int64_t k = std::llround(t.length / step.length);
        if (k >= 1 && std::abs(t.length - k * step.length) <=
                          options.step_tolerance * step.length) {
          g.members.push_back(t.id);
          range.Add(t.coverage);
          largest = std::max(largest, k);
        } else {
          rest.push_back(t);
        }
      }
      g.order = static_cast<int32_t>(largest + 1);
      std::sort(g.members.begin(), g.members.end());
      found.push_back(std::move(g));
      coverage.push_back(range);
      remaining = std::move(rest);
    }
    // Lone translations of no common step: an extrusion when there are
    // enough of them; patterns of a larger region than it stand apart.
    // An extrusion of faces along the direction takes its lone
    // translations too.
    Family f;
    if (face_family < face_extrusions.size()) {
      f = std::move(face_extrusions[face_family]);
      face_used[face_family] = 1;
    } else {
      f.axis.direction = direction;
    }
    f.coverage = -1e300;
    int32_t lone = 0;
    for (const SymmetryGroup& g : found) lone += g.members.size() == 1 ? 1 : 0;
    const bool evidence = lone >= options.min_continuous_members;
    if (evidence)
      for (size_t i = 0; i < found.size(); ++i) {
        if (found[i].members.size() != 1) continue;
        f.members.push_back(found[i].members[0]);
        f.coverage = std::max(f.coverage, coverage[i].max);
      }
    if (!evidence && f.faces.empty()) {
      out.linear.insert(out.linear.end(), found.begin(), found.end());
      continue;
    }
    for (size_t i = 0; i < found.size(); ++i) {
      if (found[i].members.size() == 1) {
        if (!evidence) out.linear.push_back(std::move(found[i]));  // faces only
        continue;
      }
      if (!evidence || coverage[i].min > f.Extent() + options.coverage_slack) {
        out.linear.push_back(std::move(found[i]));
      } else {
        f.members.insert(f.members.end(), found[i].members.begin(),
                         found[i].members.end());
      }
    }
    out.extrusions.push_back(std::move(f));
  }
  for (size_t k = 0; k < face_extrusions.size(); ++k)
    if (!face_used[k]) out.extrusions.push_back(std::move(face_extrusions[k]));
  return out;
}

void SortMembers(std::vector<int32_t>* members) {
  std::sort(members->begin(), members->end());
  members->erase(std::unique(members->begin(), members->end()),
                 members->end());
}

// By smallest member id; groups of faces only after those, by smallest
// face.
void SortGroups(std::vector<SymmetryGroup>* groups) {
  std::stable_sort(groups->begin(), groups->end(),
                   [](const SymmetryGroup& a, const SymmetryGroup& b) {
                     if (a.members.empty() != b.members.empty()) return b.members.empty();
                     if (!a.members.empty()) return a.members.front() < b.members.front();
                     if (a.faces.empty() || b.faces.empty()) return b.faces.empty() && !a.faces.empty();
                     return a.faces.front() < b.faces.front();
                   });
}

bool PlaneContainsLine(const IsometryParams& mirror, const Line& l,
                       const Tolerances& tol) {
  const Vec3 normal = mirror.plane_normal.normalized();
  return std::abs(normal.dot(l.direction)) <= tol.sin_perpendicular &&
         std::abs((l.point - mirror.plane_point).dot(normal)) <= tol.distance;
}

// A half-turn axis perpendicular to `l` that meets it.
bool PerpendicularHalfTurn(const CyclicCandidate& c, const Line& l,
                           const Tolerances& tol) {
  return c.order == 2 &&
         std::abs(c.axis.direction.dot(l.direction)) <= tol.sin_perpendicular &&
         LineLineDistance(l, c.axis) <= tol.distance;
}

std::vector<SymmetryGroup> Groups(const std::vector<Symmetry>& symmetries,
                                  FaceFamilies face_families, const Vec3& centroid,
                                  double diagonal, const GroupOptions& options) {
  assert(diagonal > 0.0);
  Tolerances tol;
  tol.angle = options.angle_tolerance_deg * kPi / 180.0;
  tol.cos_parallel = std::cos(tol.angle);
  tol.sin_perpendicular = std::sin(tol.angle);
  tol.distance = options.axis_tolerance * diagonal;

  RotationGroups rotations =
      GroupRotations(symmetries, tol, options, std::move(face_families.revolutions));
  std::vector<CyclicCandidate>& cyclic = rotations.cyclic;
  // Main axes first: highest order, then most members, then smallest id.
  std::stable_sort(cyclic.begin(), cyclic.end(),
                   [](const CyclicCandidate& a, const CyclicCandidate& b) {
                     if (a.order != b.order) return a.order > b.order;
                     if (a.members.size() != b.members.size())
                       return a.members.size() > b.members.size();
                     return a.members.front() < b.members.front();
                   });

  std::vector<const Symmetry*> mirrors;
  for (const Symmetry& s : symmetries)
    if (s.params.cls == IsometryClass::kReflection) mirrors.push_back(&s);
  std::vector<uint8_t> mirror_used(mirrors.size(), 0);

  // Revolutions take the rotation-like symmetries about their axis that
  // cover no more than they do: screws and rotoreflections about it, mirror
  // planes through it, half-turns about axes perpendicular to it.
  std::vector<SymmetryGroup> revolution_out;
  for (const Family& f : rotations.revolutions) {
    const double limit = f.Extent() + options.coverage_slack;
    SymmetryGroup group;
    group.type = GroupType::kRevolution;
    group.order = 0;
    group.axis_direction = CanonicalDirection(f.axis.direction);
    group.axis_point = NearestOnLine(f.axis, centroid);
    group.members = f.members;
    group.faces = f.faces;
    group.coverage = f.face_coverage;
    for (const Symmetry& s : symmetries) {
      if (s.coverage > limit) continue;
      const Line axis{s.params.axis_point, s.params.axis_direction.normalized()};
      if (s.params.cls == IsometryClass::kScrew && SameLine(f.axis, axis, tol))
        group.members.push_back(s.id);
      if (s.params.cls == IsometryClass::kRotoreflection &&
          std::abs(axis.direction.dot(f.axis.direction)) >= tol.cos_parallel &&
          PointLineDistance(s.params.axis_point, f.axis) <= tol.distance)
        group.members.push_back(s.id);
    }
    for (size_t m = 0; m < mirrors.size(); ++m) {
      if (mirrors[m]->coverage > limit ||
          !PlaneContainsLine(mirrors[m]->params, f.axis, tol))
        continue;
      group.members.push_back(mirrors[m]->id);
      mirror_used[m] = 1;
    }
    for (CyclicCandidate& c : cyclic) {
      if (c.absorbed || c.coverage.max > limit ||
          !PerpendicularHalfTurn(c, f.axis, tol))
        continue;
      c.absorbed = true;
      group.members.insert(group.members.end(), c.members.begin(),
                           c.members.end());
    }
    SortMembers(&group.members);
    revolution_out.push_back(std::move(group));
  }

  std::vector<SymmetryGroup> dihedral, cyclic_out, mirror_out;
  for (size_t g = 0; g < cyclic.size(); ++g) {
    CyclicCandidate& main = cyclic[g];
    if (main.absorbed) continue;
    SymmetryGroup group;
    group.order = main.order;
    group.axis_direction = CanonicalDirection(main.axis.direction);
    group.axis_point = NearestOnLine(main.axis, centroid);
    group.members = main.members;
    bool extra = false;
    for (size_t m = 0; m < mirrors.size(); ++m) {
      if (!PlaneContainsLine(mirrors[m]->params, main.axis, tol)) continue;
      group.members.push_back(mirrors[m]->id);
      mirror_used[m] = 1;
      extra = true;
    }
    for (size_t o = 0; o < cyclic.size(); ++o) {
      CyclicCandidate& other = cyclic[o];
      if (o == g || other.absorbed || !PerpendicularHalfTurn(other, main.axis, tol))
        continue;
      other.absorbed = true;
      group.members.insert(group.members.end(), other.members.begin(),
                           other.members.end());
      extra = true;
    }
    SortMembers(&group.members);
    group.type = extra ? GroupType::kDihedral : GroupType::kCyclic;
    if (extra) main.absorbed = true;
    (extra ? dihedral : cyclic_out).push_back(std::move(group));
  }
  for (size_t m = 0; m < mirrors.size(); ++m) {
    if (mirror_used[m]) continue;
    SymmetryGroup group;
    group.type = GroupType::kMirror;
    group.order = 2;
    group.members = {mirrors[m]->id};
    mirror_out.push_back(std::move(group));
  }

  Patterns patterns =
      GroupTranslations(symmetries, tol, options, std::move(face_families.extrusions));
  std::vector<SymmetryGroup> extrusion_out;
  for (const Family& f : patterns.extrusions) {
    SymmetryGroup group;
    group.type = GroupType::kExtrusion;
    group.order = 0;
    group.axis_direction = CanonicalDirection(f.axis.direction);
    group.members = f.members;
    group.faces = f.faces;
    group.coverage = f.face_coverage;
    SortMembers(&group.members);
    extrusion_out.push_back(std::move(group));
  }

  std::vector<SymmetryGroup> out;
  for (std::vector<SymmetryGroup>* part :
       {&dihedral, &cyclic_out, &revolution_out, &patterns.linear,
        &extrusion_out, &mirror_out}) {
    SortGroups(part);
    out.insert(out.end(), part->begin(), part->end());
  }
  // Coverage of the groups of symmetries: their largest member's.
  for (SymmetryGroup& g : out) {
    if (!g.faces.empty()) continue;
    g.coverage = 0.0;
    for (int32_t id : g.members)
      for (const Symmetry& s : symmetries)
        if (s.id == id) g.coverage = std::max(g.coverage, s.coverage);
  }
  return out;
}

}  // namespace

std::vector<SymmetryGroup> FindSymmetryGroups(
    const std::vector<Symmetry>& symmetries, const Vec3& centroid,
    double diagonal, const GroupOptions& options) {
  return Groups(symmetries, {}, centroid, diagonal, options);
}

std::vector<SymmetryGroup> FindSymmetryGroups(const std::vector<Symmetry>& symmetries,
                                              const ModelInfo& info,
                                              const GroupOptions& options) {
  return Groups(symmetries, FamiliesOfFaces(info), info.centroid, info.diagonal, options);
}

}  // namespace isodex
