// Generated mechanical parts with their true global symmetry (issue 9):
// plates with hole patterns, flanges with n bolt holes, gears with n teeth,
// L-brackets, boxes with fillets, hex nuts, extrusions, solids of
// revolution and asymmetric negatives, each in a seeded random pose, with
// the point group of the part as plain values (no OpenCASCADE types in the
// truth). `isodex generate --family mechanical` writes them;
// `isodex evaluate-mechanical` scores detection against them.
#ifndef ISODEX_EVAL_MODELS_MECHANICAL_PARTS_H_
#define ISODEX_EVAL_MODELS_MECHANICAL_PARTS_H_

#include <TopoDS_Shape.hxx>

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry.h"
#include "core/isometry.h"

namespace isodex {

struct TrueMirror {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();
};

// A rotation axis of order n (the rotations by multiples of 360/n about it
// are symmetries, no finer ones); order 0: a continuous axis (every
// rotation about it). For a rotoreflection axis: S_order (rotation by
// 360/order then the mirror perpendicular to the axis through `point`).
struct TrueAxis {
  Vec3 point = Vec3::Zero();
  Vec3 direction = Vec3::UnitZ();
  int32_t order = 2;
};

// The true global symmetry group of a part.
//   schoenflies: as core/part_symmetry.h names it (C_1, C_s, C_2v, D_6h,
//     C_inf_v, D_inf_h, O_h ...).
//   elements: every element of the group except the identity when the
//     group is finite; with a continuous axis, the elements of a finite
//     subgroup F such that the group is {R o g : g in F or g = identity,
//     R any rotation about the continuous axis}.
//   continuous_axis: true when `axes` holds an axis of order 0 (the first
//     axis then); mirrors containing that axis and half-turns perpendicular
//     to it are then implied and not listed.
//   mirrors, axes (finite orders, the maximal order on each axis),
//     rotoreflections (S_2n axes, n >= 2; the inversion is `inversion`)
//     are derived from the elements (DeriveTruthLists).
struct MechanicalTruth {
  std::string schoenflies = "C_1";
  std::vector<RigidTransform> elements;
  bool continuous_axis = false;
  std::vector<TrueMirror> mirrors;
  std::vector<TrueAxis> axes;
  std::vector<TrueAxis> rotoreflections;
  bool inversion = false;
};

struct MechanicalPart {
  std::string name;         // unique, file-name safe, e.g. "flange-n6-hub"
  std::string family;       // plate, flange, gear, bracket, box, nut,
                            // extrusion, revolution, negative
  std::string description;  // one line
  RigidTransform pose;      // local frame -> the written part
  Vec3 center = Vec3::Zero();  // bounding-box centre (posed)
  double diagonal = 0.0;       // bounding-box diagonal
  TopoDS_Shape shape;          // posed
  MechanicalTruth truth;       // posed
};

struct MechanicalOptions {
  uint64_t seed = 1;       // poses
  bool include_large = false;  // also the ~500-face benchmark plate
};

// The evaluation set (about 40 parts), deterministic in the seed.
std::vector<MechanicalPart> MakeMechanicalParts(const MechanicalOptions& options);

// A plate of about 500 mostly planar faces: a grid of rectangular pockets
// and bosses on a rectangular plate (the detect benchmark). `cells` per
// side; 10 gives 506 faces. Its true group is C_4v (the pockets are on
// the top only). Posed like the other parts (seeded).
MechanicalPart MakePocketPlate(int cells, uint64_t seed);

// The finite closure of `generators` under composition (identity
// excluded), elements matched within `tolerance` (relative to `scale`, a
// length of the part, for translations). At most `max_elements`; fails
// past that (an infinite generator set).
absl::StatusOr<std::vector<RigidTransform>> GroupClosure(
    const std::vector<RigidTransform>& generators, double scale, int max_elements = 512,
    double tolerance = 1e-7);

// Fills mirrors, axes (after a continuous axis already in `axes`, if any),
// rotoreflections and inversion from `truth.elements`.
void DeriveTruthLists(MechanicalTruth& truth, const Vec3& center, double diagonal);

// Largest displacement |a(x) - b(x)| over the corners of the cube of
// half-size diagonal/2 about `center`, divided by `diagonal`: how far
// apart two isometries are over the part.
double IsometryGap(const RigidTransform& a, const RigidTransform& b, const Vec3& center,
                   double diagonal);

// True when `t` is in the group within `tolerance` (IsometryGap), the
// identity included.
bool InTrueGroup(const MechanicalTruth& truth, const RigidTransform& t, const Vec3& center,
                 double diagonal, double tolerance = 0.01);

// JSON text (schema isodex.mechanical-truth/1) and back.
std::string MechanicalTruthJson(const MechanicalPart& part);
struct ParsedMechanicalTruth {
  std::string name, family;
  Vec3 center = Vec3::Zero();
  double diagonal = 0.0;
  MechanicalTruth truth;
};
absl::StatusOr<ParsedMechanicalTruth> ParseMechanicalTruthJson(const std::string& text);

}  // namespace isodex

#endif  // ISODEX_EVAL_MODELS_MECHANICAL_PARTS_H_
