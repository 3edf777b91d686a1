#include "eval/symmetry_labels.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>

#include "core/detection.h"
#include "core/part_symmetry.h"
#include "eval/sampled_surface.h"
#include "eval/symmetry_candidates.h"

namespace isodex {
namespace {

constexpr double kPi = 3.14159265358979323846;

double Radians(double deg) { return deg * kPi / 180.0; }

// The smallest n in [2, max_order] with angle a multiple of 360/n degrees
// within tolerance; 0 when none.
int32_t OrderOfAngle(double angle, int32_t max_order, double tolerance) {
  for (int32_t n = 2; n <= max_order; ++n) {
    const double step = 2.0 * kPi / n;
    const double k = std::round(angle / step);
    if (k >= 1 && std::abs(angle - k * step) <= tolerance) return n;
  }
  return 0;
}

// What was found about one candidate direction.
struct DirectionState {
  Vec3 direction;
  // Points of the mirror plane and of the axis: the centroid, unless a
  // test passed only after Refine moved them.
  Vec3 mirror_point = Vec3::Zero();
  Vec3 axis_point = Vec3::Zero();
  bool mirror_tested = false;
  double mirror_coverage = 0.0;  // when kept
  bool mirror = false;
  std::map<int32_t, double> rotation_coverage;  // order -> coverage, tested orders
  int32_t order = 1;                            // largest passing order
  bool continuous = false;
  bool plane_through_tested = false;  // continuous: a plane containing it
  double axis_coverage = 0.0;
};

// Runs the tests on candidate directions, remembering every result.
class ElementTester {
 public:
  ElementTester(const SampledSurface& surface, const Vec3& centroid, double diagonal,
                const LabelOptions& options, std::vector<LabelTest>* record)
      : surface_(surface),
        c_(centroid),
        diagonal_(diagonal),
        options_(options),
        record_(record),
        directions_(options.dedup_angle_deg) {}

  // Tests d (new or known) as a mirror normal and as an axis, with the
  // extra rotation order `hint` (0: none). Returns its index.
  // Directions perpendicular to a continuous axis are skipped once one
  // plane containing that axis has been tested: every such plane is a
  // mirror when one is, and the half-turns about them follow from the
  // mirror perpendicular to the axis (a washer would otherwise keep
  // hundreds of them).
  int32_t Test(const Vec3& d, int32_t hint = 0) {
    const double norm = d.norm();
    if (!(norm > 1e-9)) return -1;
    for (const Vec3& c : continuous_)
      if (std::abs(c.dot(d) / norm) <= sin_perpendicular_) return -1;
    const int32_t i = directions_.Add(d);
    if (i < 0) return -1;
    if (i == static_cast<int32_t>(states_.size())) {
      DirectionState fresh;
      fresh.direction = directions_.dirs()[i];
      fresh.mirror_point = fresh.axis_point = c_;
      states_.push_back(fresh);
    }
    DirectionState& s = states_[i];
    if (!s.mirror_tested) {
      s.mirror_tested = true;
      s.mirror_coverage =
          Run("mirror", s.direction, 0.0, MirrorMatrix(s.direction), &s.mirror_point);
      s.mirror = s.mirror_coverage >= options_.min_coverage;
    }
    TestAxis(s, hint);
    if (states_[i].continuous && !states_[i].plane_through_tested) {
      states_[i].plane_through_tested = true;
      const Vec3 a = states_[i].direction;
      Test(a.cross(std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()));
      continuous_.push_back(a);
    }
    return i;
  }

  // The rotoreflection by 360/m degrees about the line through *point
  // along d; the inversion through *point; any linear map about *point.
  // Coverage; *point moves when only a refined point passes.
  double Rotoreflection(const Vec3& d, int32_t m, Vec3* point) {
    const Mat3 linear = MirrorMatrix(d) * Eigen::AngleAxisd(2.0 * kPi / m, d).toRotationMatrix();
    return Run("rotoreflection", d, 360.0 / m, linear, point);
  }
  double Inversion(Vec3* point) {
    return Run("inversion", Vec3::UnitZ(), 0.0, -Mat3::Identity(), point);
  }
  double Linear(const Mat3& linear, Vec3* point) {
    return Run("product", Vec3::UnitZ(), 0.0, linear, point);
  }

  std::vector<DirectionState>& states() { return states_; }
  // Index of the known direction within the dedup angle of d, or -1.
  int32_t Find(const Vec3& d) const { return directions_.Find(d); }
  int32_t candidates() const { return static_cast<int32_t>(states_.size()); }

 private:
  // The test of x -> linear (x - *point) + *point; when it fails, once
  // more about the refined point (SampledSurface::Refine), which replaces
  // *point if that passes.
  double Run(const char* kind, const Vec3& d, double angle_deg, const Mat3& linear, Vec3* point) {
    const bool exact = record_ != nullptr;
    const RigidTransform t{linear, *point - linear * *point};
    double coverage = surface_.Coverage(t, options_.min_coverage, !exact);
    Vec3 q = *point, used = *point;
    if (coverage < options_.min_coverage && options_.refine &&
        surface_.Refine(linear, options_.min_coverage - 0.1,
                        (1.0 - options_.min_coverage) * diagonal_, &q)) {
      const double refined =
          surface_.Coverage({linear, q - linear * q}, options_.min_coverage, !exact);
      if (refined >= options_.min_coverage) *point = q;
      if (refined > coverage) {
        coverage = refined;
        used = q;
      }
    }
    if (record_) record_->push_back({kind, d, angle_deg, used, coverage});
    return coverage;
  }

  Mat3 Turn(const Vec3& d, double angle) const {
    return Eigen::AngleAxisd(angle, d).toRotationMatrix();
  }

  // Whether the rotation by 360/n passes (cached per direction and n).
  // An order above the tested range counts only when its divisors in that
  // range passed (they were tested first: C_n contains C_d) and its power
  // nearest a half-turn (k = floor(n/2)) passes too: on a part that is
  // round but for features of a few percent of the area, small turns pass
  // (360/57 on a flange with a hub) where large ones do not.
  bool Rotation(DirectionState& s, int32_t n) {
    auto it = s.rotation_coverage.find(n);
    if (it == s.rotation_coverage.end()) {
      double c =
          Run("rotation", s.direction, 360.0 / n, Turn(s.direction, 2.0 * kPi / n), &s.axis_point);
      if (n > options_.max_tested_order && c >= options_.min_coverage) {
        for (int32_t d = 2; d <= options_.max_tested_order; ++d)
          if (n % d == 0 &&
              !(s.rotation_coverage.count(d) && s.rotation_coverage[d] >= options_.min_coverage))
            c = 0.0;
        const int32_t k = n / 2;
        if (c > 0.0)
          c = std::min(c, Run("rotation", s.direction, 360.0 * k / n,
                              Turn(s.direction, 2.0 * kPi * k / n), &s.axis_point));
      }
      it = s.rotation_coverage.emplace(n, c).first;
    }
    const bool pass = it->second >= options_.min_coverage;
    if (pass && n > s.order) {
      s.order = n;
      s.axis_coverage = it->second;
    }
    return pass;
  }

  // Orders 2..max_tested_order; all passing: the continuous test (15
  // degrees and three angles of no finite order); otherwise multiples of
  // the largest passing order and the hint, up to max_order.
  void TestAxis(DirectionState& s, int32_t hint) {
    if (s.continuous) return;
    bool all = true;
    for (int32_t n = 2; n <= options_.max_tested_order; ++n) all &= Rotation(s, n);
    if (all && !s.rotation_coverage.count(-1)) {
      s.rotation_coverage[-1] = 0.0;  // the continuous test ran
      double worst = 1.0;
      for (double angle : {2.0 * kPi / 24.0, 1.0, std::sqrt(2.0), kPi * (std::sqrt(5.0) - 1.0)}) {
        const double c = Run("rotation", s.direction, angle * 180.0 / kPi, Turn(s.direction, angle),
                             &s.axis_point);
        worst = std::min(worst, c);
        if (c < options_.min_coverage) break;
      }
      if (worst >= options_.min_coverage) {
        s.continuous = true;
        s.order = 0;
        s.axis_coverage = worst;
        return;
      }
    }
    if (s.order >= 2)
      for (int32_t n = 2 * s.order; n <= options_.max_order; n += s.order) Rotation(s, n);
    if (hint > s.order && hint <= options_.max_order) {
      // An order a product's angle implies (two mirrors of a 17-tooth
      // gear); Rotation checks its divisors and near-half-turn power.
      Rotation(s, hint);
      if (s.order == hint)
        for (int32_t n = 2 * hint; n <= options_.max_order; n += hint) Rotation(s, n);
    }
  }

  const SampledSurface& surface_;
  Vec3 c_;
  double diagonal_;
  const LabelOptions& options_;
  std::vector<LabelTest>* record_;
  DirectionSet directions_;
  std::vector<DirectionState> states_;
  std::vector<Vec3> continuous_;  // continuous axes with a plane through them tested
  double sin_perpendicular_ = std::sin(Radians(1.0));
};

// Non-maximum suppression of kept elements closer than merge_angle_deg:
// the best mirror (coverage) and the best axis (continuous, then order,
// then coverage) of each neighbourhood stay.
void MergeNearbyElements(std::vector<DirectionState>& states, const LabelOptions& options) {
  const double cos_merge = std::cos(Radians(options.merge_angle_deg));
  std::vector<size_t> idx(states.size());
  std::iota(idx.begin(), idx.end(), 0);
  auto near = [&](size_t a, size_t b) {
    return std::abs(states[a].direction.dot(states[b].direction)) >= cos_merge;
  };
  std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
    return states[a].mirror_coverage > states[b].mirror_coverage;
  });
  std::vector<size_t> winners;
  for (size_t i : idx) {
    if (!states[i].mirror) continue;
    bool shadowed = false;
    for (size_t w : winners) shadowed |= near(i, w);
    if (shadowed)
      states[i].mirror = false;
    else
      winners.push_back(i);
  }
  auto rank = [&](const DirectionState& s) {
    return std::make_tuple(s.continuous, s.order, s.axis_coverage);
  };
  std::stable_sort(idx.begin(), idx.end(),
                   [&](size_t a, size_t b) { return rank(states[a]) > rank(states[b]); });
  winners.clear();
  for (size_t i : idx) {
    DirectionState& s = states[i];
    if (!s.continuous && s.order < 2) continue;
    bool shadowed = false;
    for (size_t w : winners) shadowed |= near(i, w);
    if (!shadowed) {
      winners.push_back(i);
      continue;
    }
    s.continuous = false;
    s.order = 1;
  }
}

// A kept finite element of a direction: its mirror or its axis's
// smallest rotation.
struct KeptElement {
  int32_t state = 0;
  bool mirror = false;
  Mat3 linear = Mat3::Identity();
  double coverage = 0.0;
};

std::vector<KeptElement> KeptElements(const std::vector<DirectionState>& states) {
  std::vector<KeptElement> out;
  for (size_t i = 0; i < states.size(); ++i) {
    const DirectionState& s = states[i];
    if (s.mirror)
      out.push_back({static_cast<int32_t>(i), true, MirrorMatrix(s.direction), s.mirror_coverage});
    if (!s.continuous && s.order >= 2)
      out.push_back({static_cast<int32_t>(i), false,
                     Eigen::AngleAxisd(2.0 * kPi / s.order, s.direction).toRotationMatrix(),
                     s.axis_coverage});
  }
  return out;
}

// Closes the kept elements over composition: the axes of products of two
// kept elements (with the order their angle implies) and the images of
// kept directions under kept elements are tested too, until nothing new
// is kept (at most four rounds), nearby elements merged before each
// round. Finds the 3-fold axes of a cube from its 4-fold ones, and orders
// above max_tested_order from pairs of mirrors.
void CloseOverComposition(ElementTester& tester, const LabelOptions& options) {
  constexpr size_t kMaxGenerators = 32;
  const double angle_tol = Radians(options.dedup_angle_deg);
  size_t kept_before = 0;
  for (int round = 0; round < 4; ++round) {
    MergeNearbyElements(tester.states(), options);
    std::vector<KeptElement> kept = KeptElements(tester.states());
    if (kept.size() == kept_before) break;
    kept_before = kept.size();
    // The best kMaxGenerators generate: on a nearly round part dozens of
    // mirrors pass, and the products of the weak ones are noise.
    std::stable_sort(kept.begin(), kept.end(), [](const KeptElement& a, const KeptElement& b) {
      return a.coverage > b.coverage;
    });
    if (kept.size() > kMaxGenerators) kept.resize(kMaxGenerators);
    std::vector<Mat3> g;
    for (const KeptElement& k : kept) g.push_back(k.linear);
    std::vector<std::pair<Vec3, int32_t>> proposals;
    for (size_t i = 0; i < g.size(); ++i)
      for (size_t j = 0; j < g.size(); ++j) {
        const Mat3 p = g[i] * g[j];
        const bool direct = p.determinant() > 0;
        const Eigen::AngleAxisd aa(direct ? p : Mat3(-p));
        if (aa.angle() < angle_tol) continue;
        proposals.push_back(
            {aa.axis(), direct ? OrderOfAngle(aa.angle(), options.max_order, angle_tol) : 0});
      }
    std::vector<Vec3> kept_dirs;
    for (const DirectionState& s : tester.states())
      if (s.mirror || s.order >= 2) kept_dirs.push_back(s.direction);
    for (const Mat3& m : g)
      for (const Vec3& d : kept_dirs) proposals.push_back({m * d, 0});
    for (const auto& [d, hint] : proposals) tester.Test(d, hint);
  }
}

// Whether the linear map p (about the centroid) is in the group of the
// kept elements: a rotation about a kept axis by a multiple of its angle
// (any angle about a continuous one), a kept mirror (or one containing a
// continuous axis), or another rotoreflection that passes the test.
class KeptGroup {
 public:
  KeptGroup(ElementTester& tester, const Vec3& centroid, const LabelOptions& options)
      : tester_(tester),
        c_(centroid),
        options_(options),
        angle_tol_(Radians(std::max(1.0, options.dedup_angle_deg))) {}

  bool Contains(const Mat3& p) {
    if ((p - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-6) return true;
    const std::vector<DirectionState>& states = tester_.states();
    if (p.determinant() > 0) {
      const Eigen::AngleAxisd aa(p);
      // A half-turn about a line perpendicular to a continuous axis whose
      // perpendicular plane is a mirror (D_inf_h): those directions are
      // not tested (ElementTester::Test).
      if (std::abs(aa.angle() - kPi) <= angle_tol_)
        for (const DirectionState& s : states)
          if (s.continuous && s.mirror &&
              std::abs(s.direction.dot(aa.axis())) <= std::sin(angle_tol_))
            return true;
      const int32_t i = tester_.Find(aa.axis());
      if (i < 0) return false;
      const DirectionState& s = states[i];
      if (s.continuous) return true;
      if (s.order < 2) return false;
      const double step = 2.0 * kPi / s.order;
      return std::abs(aa.angle() - std::round(aa.angle() / step) * step) <= angle_tol_;
    }
    const Eigen::AngleAxisd aa(Mat3(-p));
    if (std::abs(aa.angle() - kPi) <= angle_tol_) {  // a mirror, normal aa.axis()
      for (const DirectionState& s : states)
        if (s.continuous && std::abs(s.direction.dot(aa.axis())) <= std::sin(angle_tol_))
          return true;
      const int32_t i = tester_.Find(aa.axis());
      return i >= 0 && states[i].mirror;
    }
    return Passes(p);
  }

 private:
  bool Passes(const Mat3& p) {
    for (const auto& [m, pass] : tested_)
      if ((m - p).cwiseAbs().maxCoeff() < 1e-6) return pass;
    Vec3 point = c_;
    const bool pass = tester_.Linear(p, &point) >= options_.min_coverage;
    tested_.push_back({p, pass});
    return pass;
  }

  ElementTester& tester_;
  Vec3 c_;
  const LabelOptions& options_;
  double angle_tol_;
  std::vector<std::pair<Mat3, bool>> tested_;  // rotoreflections tested
};

// Makes the kept elements a group: while the product of two kept
// elements (or of one with itself) is not in the kept group, the weaker
// (lower coverage) of the pair is to blame, and the weakest of the blamed
// is dropped; an axis drops to its next lower passing order. On a
// nearly round part (a radial capacitor whose leads are 4% of its area)
// mirrors at many angles pass on their own, and on a small one mirrors
// half a degree off the true ones are within the distance tolerance;
// pairs of them compose to rotations the axis does not have.
void KeepConsistentElements(ElementTester& tester, const Vec3& centroid,
                            const LabelOptions& options) {
  KeptGroup group(tester, centroid, options);
  std::vector<DirectionState>& states = tester.states();
  for (;;) {
    const std::vector<KeptElement> kept = KeptElements(states);
    int32_t blamed = -1;  // index into kept
    for (size_t i = 0; i < kept.size(); ++i)
      for (size_t j = i; j < kept.size(); ++j) {
        const size_t weaker = kept[j].coverage < kept[i].coverage ? j : i;
        if (blamed >= 0 && kept[weaker].coverage >= kept[blamed].coverage) continue;
        if (!group.Contains(kept[i].linear * kept[j].linear) ||
            !group.Contains(kept[j].linear * kept[i].linear))
          blamed = static_cast<int32_t>(weaker);
      }
    if (blamed < 0) return;
    const KeptElement& g = kept[blamed];
    DirectionState& s = states[g.state];
    if (g.mirror) {
      s.mirror = false;
    } else {
      const int32_t n = s.order;
      s.order = 1;
      for (const auto& [m, c] : s.rotation_coverage)
        if (m >= 2 && m < n && c >= options.min_coverage && m > s.order) {
          s.order = m;
          s.axis_coverage = c;
        }
    }
  }
}

// The point group of the kept elements by core/part_symmetry.h's rule:
// each element becomes a whole-part Symmetry (coverage from the test,
// no patches), a continuous axis a revolution group.
std::string NameGroup(const SymmetryLabels& labels, const std::vector<DirectionState>& states,
                      const LabelOptions& options) {
  std::vector<Symmetry> symmetries;
  std::vector<SymmetryGroup> groups;
  auto add = [&](IsometryClass cls, const Vec3& d, double angle, double coverage,
                 const Vec3& point) {
    Symmetry s;
    s.id = static_cast<int32_t>(symmetries.size());
    s.params.cls = cls;
    s.params.axis_point = s.params.plane_point = point;
    s.params.axis_direction = s.params.plane_normal = d;
    s.params.angle = angle;
    s.coverage = coverage;
    symmetries.push_back(s);
    return s.id;
  };
  for (const DirectionState& s : states) {
    if (s.mirror)
      add(IsometryClass::kReflection, s.direction, 0.0, s.mirror_coverage, s.mirror_point);
    if (s.continuous) {
      SymmetryGroup g;
      g.type = GroupType::kRevolution;
      g.order = 0;
      g.axis_point = s.axis_point;
      g.axis_direction = s.direction;
      g.coverage = s.axis_coverage;
      g.members = {add(IsometryClass::kRotation, s.direction, 2.0 * kPi / 24.0, s.axis_coverage,
                       s.axis_point)};
      groups.push_back(g);
    } else if (s.order >= 2) {
      add(IsometryClass::kRotation, s.direction, 2.0 * kPi / s.order, s.axis_coverage,
          s.axis_point);
    }
  }
  if (labels.inversion)
    add(IsometryClass::kRotoreflection, Vec3::UnitZ(), kPi, labels.inversion_coverage,
        labels.inversion_point);
  for (const LabelAxis& a : labels.rotoreflections)
    add(IsometryClass::kRotoreflection, a.direction, 2.0 * kPi / a.order, a.coverage, a.point);
  PartSymmetryOptions part;
  part.min_coverage = options.min_coverage;
  part.min_face_overlap = 0.0;
  part.angle_tolerance_deg = std::max(1.0, options.dedup_angle_deg);
  part.max_order = options.max_order;
  return WholePartSymmetry(symmetries, groups, labels.diagonal, part).schoenflies;
}

// Lists the kept elements; with a continuous axis, leaves out the mirrors
// containing it and the half-turns perpendicular to it (implied).
void ListElements(const std::vector<DirectionState>& states, SymmetryLabels& labels) {
  const double sin_tol = std::sin(Radians(1.0));
  std::vector<Vec3> continuous;
  for (const DirectionState& s : states)
    if (s.continuous) continuous.push_back(s.direction);
  auto implied_mirror = [&](const Vec3& n) {
    for (const Vec3& d : continuous)
      if (std::abs(n.dot(d)) <= sin_tol) return true;
    return false;
  };
  auto implied_half_turn = [&](const Vec3& a) {
    for (const Vec3& d : continuous)
      if (std::abs(a.dot(d)) <= sin_tol) return true;
    return false;
  };
  // Points: of the plane (axis) nearest the centroid.
  const Vec3& c = labels.centroid;
  for (const DirectionState& s : states) {
    const Vec3& d = s.direction;
    const Vec3 plane_point = c + (s.mirror_point - c).dot(d) * d;
    const Vec3 axis_point = s.axis_point + (c - s.axis_point).dot(d) * d;
    if (s.mirror && !implied_mirror(d))
      labels.mirrors.push_back({d, plane_point, s.mirror_coverage});
    if (s.continuous) {
      labels.axes.push_back({d, axis_point, 0, true, s.axis_coverage});
    } else if (s.order >= 2 && !(s.order == 2 && implied_half_turn(d))) {
      labels.axes.push_back({d, axis_point, s.order, false, s.axis_coverage});
    }
  }
  for (LabelAxis& a : labels.rotoreflections)
    a.point = a.point + (c - a.point).dot(a.direction) * a.direction;
  std::stable_sort(labels.axes.begin(), labels.axes.end(),
                   [](const LabelAxis& a, const LabelAxis& b) {
                     if (a.continuous != b.continuous) return a.continuous;
                     return a.order > b.order;
                   });
}

}  // namespace

SymmetryLabels LabelSymmetry(const SampleNet& net, const ModelInfo& info,
                             const LabelOptions& options) {
  SymmetryLabels labels;
  labels.centroid = info.centroid;
  labels.diagonal = info.diagonal;
  labels.min_coverage = options.min_coverage;
  labels.distance_tolerance = options.distance_tolerance;
  labels.samples = net.size();
  if (net.points.empty() || !(info.diagonal > 0.0)) return labels;

  // Index the samples; test every candidate direction; close over
  // composition; then the inversion and the rotoreflections of kept axes.
  const SampledSurface surface(net, options.distance_tolerance * info.diagonal,
                               options.normal_tolerance_deg, options.seed);
  ElementTester tester(surface, info.centroid, info.diagonal, options,
                       options.record_tests ? &labels.tests : nullptr);
  for (const Vec3& d : CandidateDirections(net, info, options)) tester.Test(d);
  CloseOverComposition(tester, options);
  MergeNearbyElements(tester.states(), options);
  KeepConsistentElements(tester, info.centroid, options);
  labels.candidates = tester.candidates();

  labels.inversion_point = info.centroid;
  labels.inversion_coverage = tester.Inversion(&labels.inversion_point);
  labels.inversion = labels.inversion_coverage >= options.min_coverage;
  // S_m about a kept axis of order n: m = 2n (D_nd, S_2n) or n (with a
  // perpendicular mirror); the larger passing one, m >= 3 (S_2 is the
  // inversion).
  for (const DirectionState& s : tester.states()) {
    if (s.continuous || s.order < 2) continue;
    for (int32_t m : {2 * s.order, s.order}) {
      if (m < 3) continue;
      Vec3 point = s.axis_point;
      const double c = tester.Rotoreflection(s.direction, m, &point);
      if (c >= options.min_coverage) {
        labels.rotoreflections.push_back({s.direction, point, m, false, c});
        break;
      }
    }
  }
  labels.schoenflies = NameGroup(labels, tester.states(), options);
  ListElements(tester.states(), labels);
  return labels;
}

double SymmetryCoverage(const SampleNet& net, const ModelInfo& info, const RigidTransform& t,
                        const LabelOptions& options) {
  return SymmetryCoverages(net, info, {t}, options)[0];
}

std::vector<double> SymmetryCoverages(const SampleNet& net, const ModelInfo& info,
                                      const std::vector<RigidTransform>& transforms,
                                      const LabelOptions& options) {
  std::vector<double> out(transforms.size(), 0.0);
  if (net.points.empty() || !(info.diagonal > 0.0)) return out;
  const SampledSurface surface(net, options.distance_tolerance * info.diagonal,
                               options.normal_tolerance_deg, options.seed);
  for (size_t i = 0; i < transforms.size(); ++i)
    out[i] = surface.Coverage(transforms[i], options.min_coverage, /*early_stop=*/false);
  return out;
}

}  // namespace isodex
