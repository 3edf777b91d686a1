// From validated symmetries to symmetry structure (method.md section 8,
// beyond the paper): cyclic groups of rotations about one axis, dihedral
// groups (rotations plus mirror planes containing the axis, or 2-fold axes
// perpendicular to it), lone mirror planes, linear patterns of
// translations, and the continuous groups of surfaces of revolution and
// extrusions. Pure computation over Symmetry values.
#ifndef ISODEX_CORE_SYMMETRY_GROUPS_H_
#define ISODEX_CORE_SYMMETRY_GROUPS_H_

#include <cstdint>
#include <vector>

#include "core/detection.h"
#include "core/geometry.h"
#include "core/model_info.h"

namespace isodex {

struct GroupOptions {
  // Directions count as parallel (or perpendicular) and an angle as a
  // multiple of 360/n within this angle. Default 1 degree: refined
  // isometries are far more accurate; looser tolerances let large n fit
  // arbitrary angles.
  double angle_tolerance_deg = 1.0;
  // Axes coincide, an axis lies in a mirror plane, two axes meet, when the
  // distances involved are at most axis_tolerance * diagonal.
  double axis_tolerance = 0.01;
  // Largest order n of a cyclic group.
  int32_t max_order = 64;
  // C_n needs at least ceil(min_member_fraction * floor(n/2)) distinct
  // rotations among its members (the canonical angles k 360/n,
  // k = 1..floor(n/2), that C_n has): a single rotation by an arbitrary
  // angle fits some large n within tolerance, but is no evidence for it.
  double min_member_fraction = 0.5;
  // A translation of length L is the k-th multiple of step s when
  // |L - k s| <= step_tolerance * s.
  double step_tolerance = 0.05;
  // At least this many rotations about one axis that fit no common order
  // (or translations along one direction of no common step) make a
  // continuous group: a revolution (an extrusion). Two could be chance.
  int32_t min_continuous_members = 3;
  // Coverages compared for absorbing a group into a continuous one are
  // equal within this.
  double coverage_slack = 0.01;
  // A revolution is the whole part's when it covers at least this
  // fraction of the model (its faces' area, or its members' coverage);
  // only then do the cyclic groups on its axis join it.
  double whole_part_coverage = 0.99;
};

// Groups of `symmetries` (their params.cls, canonical parameters and
// coverage are read; ids are Symmetry::id). `centroid` (the model centroid)
// fixes the reported axis points (the point of the axis nearest it);
// `diagonal` (> 0) scales the length tolerances.
//
// Cyclic (kCyclic): rotations (class kRotation only; screws are not) about a
// common axis line. The order n is the one whose multiples of 360/n fit the
// most members (ties: the smallest n), subject to min_member_fraction;
// members that fit no order are left out (and grouped again among
// themselves). A lone half-turn is C_2. order = n, axis_point/direction set.
// Revolution (kRevolution, order 0, axis set): when at least
// min_continuous_members rotations and rotoreflections about one axis fit
// no order (a surface of revolution maps onto itself under any angle; two
// rotoreflections about an axis compose to a rotation by the sum of their
// angles, so they count too), or (the ModelInfo overload) when faces are
// revolution faces about that axis (FaceInfo::revolution_face; faces set,
// coverage their area fraction). The cyclic groups found on that axis join
// it when they cover no more than its rotations of no common order (a
// chance fit of the continuum), or when it covers the whole part
// (whole_part_coverage) and they no more than it; otherwise they stand
// apart (a flange: C_6 of its bolt holes about the axis of its round
// faces; a C_n part with a round hub). Its extent is the larger of its faces' area fraction and its
// rotations' coverage; it takes, when they cover no more than that, the
// screws and rotoreflections about its axis, the mirror planes through it
// and the half-turns about axes perpendicular to it that meet it.
// Dihedral (kDihedral): a remaining cyclic group (highest order first)
// together with the reflections whose planes contain its axis and the
// half-turns about axes perpendicular to it that meet it. order = n of the
// cyclic part; members = its rotations, those half-turns, those mirrors.
// The absorbed half-turns' own C_2 groups are not reported; a mirror may
// belong to several groups.
// Mirror (kMirror): each reflection in no dihedral or revolution group;
// order 2.
// Linear pattern (kLinearPattern): translations along a common direction
// whose lengths are integer multiples of the shortest (the step);
// order = the largest multiple + 1 (the number of copies), step = the
// shortest translation, direction signed by CanonicalDirection. Others on
// that direction form patterns of their own.
// Extrusion (kExtrusion, order 0, axis_direction set): when at least
// min_continuous_members translations along one direction are lone
// patterns (no common step); the direction's other patterns join it unless
// all their members cover more than any of those translations. The
// ModelInfo overload also reports the prism faces along a direction
// (FaceInfo::prism_directions) when one of them is not planar (faces set,
// coverage their area fraction); without that translation evidence the
// patterns along it stay patterns.
// Glide reflections, and screws and rotoreflections outside revolutions,
// are not grouped.
// Output order: dihedral, cyclic, revolution, linear pattern, extrusion,
// mirror; within a type by smallest member id, groups without members
// last (by smallest face). Members are sorted ascending. coverage is set
// for every group (see SymmetryGroup::coverage).
std::vector<SymmetryGroup> FindSymmetryGroups(
    const std::vector<Symmetry>& symmetries, const Vec3& centroid,
    double diagonal, const GroupOptions& options = {});

// The same with the continuous groups of the faces (FaceInfo invariance
// fields): info gives the faces, centroid, diagonal (> 0) and area.
std::vector<SymmetryGroup> FindSymmetryGroups(const std::vector<Symmetry>& symmetries,
                                              const ModelInfo& info,
                                              const GroupOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_SYMMETRY_GROUPS_H_
