// Whole-part symmetry summary (issue 9, beyond the paper): the point group
// of the part in Schoenflies notation, from the validated symmetries that
// cover (nearly) the whole part. Pure computation over Symmetry values.
#ifndef ISODEX_CORE_PART_SYMMETRY_H_
#define ISODEX_CORE_PART_SYMMETRY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/detection.h"
#include "core/geometry.h"

namespace isodex {

struct PartSymmetryOptions {
  // A symmetry is one of the whole part when it covers at least this
  // fraction of the model's area (Symmetry::coverage). Default 0.985: the
  // union of the two patches of a whole-part symmetry is the whole surface
  // up to faces the net cannot see well (umbilic planes are still sampled
  // and grown over; tiny faces may fall below the spacing). On the
  // generated mechanical parts (issue 9) every true whole-part symmetry
  // covered more than 0.999 and the symmetries of the part without the
  // feature that breaks them (a hole off the mid-plane, one fillet, a
  // missing bolt hole) 0.90-0.983; 0.9 took those for the part's.
  double min_coverage = 0.985;
  // And each of its two patches must touch (nearly) the faces the other
  // touches: |faces(a) & faces(b)| / |faces(a) | faces(b)| at least this.
  // A map that sends one half onto the other and the other half elsewhere
  // (the 90-degree turn of an equal-leg L-bracket, taking one leg onto the
  // other) has patches whose union is the whole part but whose face sets
  // are disjoint halves; a symmetry of the whole part maps every face onto
  // a face, so both patches are the whole part.
  double min_face_overlap = 0.9;
  // As in GroupOptions: directions parallel / perpendicular, angles
  // multiples of 360/n within this; axes meet / lie in planes within
  // axis_tolerance * diagonal.
  double angle_tolerance_deg = 1.0;
  double axis_tolerance = 0.01;
  int32_t max_order = 64;
  // A revolution group of faces (SymmetryGroup::faces non-empty) makes its
  // axis continuous when its coverage (their area fraction) is at least
  // this. Default 0.99: the faces come from the exact B-rep, and a part
  // with a keyway or a flat is no revolution.
  double min_face_coverage = 0.99;
};

// The summary. `schoenflies` is one of C_1, C_s, C_i, C_n, C_nv, C_nh,
// S_2n, D_n, D_nh, D_nd (n a number), C_inf, C_inf_v, C_inf_h, D_inf_h
// (a revolution group covering the whole part), or T, T_d, T_h, O, O_h,
// I, I_h (several axes of order >= 3). `order` is n of the principal axis
// (0: continuous; 1 when there is none). `generators` are ids of symmetries
// that generate it (principal rotation with its smallest angle, then a
// mirror or perpendicular half-turn, ...); for a rotation implied by two
// mirror planes only (their composition) the two mirrors. `coverage` is the
// smallest coverage among the generators (1 for C_1: nothing to cover).
struct PartSymmetry {
  std::string schoenflies = "C_1";
  int32_t order = 1;
  Vec3 axis_point = Vec3::Zero();       // principal axis, when order != 1
  Vec3 axis_direction = Vec3::UnitZ();
  std::vector<int32_t> generators;
  double coverage = 1.0;
};

// Whether `s` is a symmetry of the whole part: it covers min_coverage of
// the model and its two patches touch the same faces (min_face_overlap).
// WholePartSymmetry builds the group from these; scorers use the same rule.
bool IsWholePartSymmetry(const Symmetry& s, const PartSymmetryOptions& options = {});

// Computed from a Detection's symmetries and groups (the store keeps
// those), so every consumer gets the same answer:
// WholePartSymmetry(detection.symmetries, detection.groups, diagonal).
// The point group of the part from `symmetries` (classes, canonical
// parameters and coverage read) and `groups` (a kRevolution group whose
// members are whole-part symmetries, or whose faces cover the part
// (min_face_coverage), makes its axis continuous; faces of revolution
// also imply every mirror plane through the axis: C_inf_v at least, and
// the coverage is at most theirs). Rotations
// implied by pairs of whole-part mirror planes (the composition of two
// mirrors at angle phi is a rotation by 2 phi about their line) count as
// rotations. `diagonal` > 0 scales the length tolerances.
PartSymmetry WholePartSymmetry(const std::vector<Symmetry>& symmetries,
                               const std::vector<SymmetryGroup>& groups,
                               double diagonal,
                               const PartSymmetryOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_PART_SYMMETRY_H_
