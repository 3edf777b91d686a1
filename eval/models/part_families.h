// The generated part families of the similarity evaluation (isodex
// generate --family similar, docs/evaluation.md): base parts (a filleted
// block with through holes and a free-form cap), their moved copies,
// mirror copies, edited variants, parts that contain a base part as a
// sub-feature, and unrelated distractors, each with its relation to its
// base part.
#ifndef ISODEX_EVAL_MODELS_PART_FAMILIES_H_
#define ISODEX_EVAL_MODELS_PART_FAMILIES_H_

#include <TopoDS_Shape.hxx>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/isometry.h"

namespace isodex {

// A block [0,dx]x[0,dy]x[0,dz] with its four vertical edges filleted
// (radius `fillet`, 0: sharp), through holes along z at (x, y) of radius r,
// and a free-form B-spline cap of size cap_x x cap_y (seeded bumps of
// height cap_amplitude) floating cap_gap above the top face at (cap_x0,
// cap_y0): a separate sheet in one compound with the block.
struct FamilyPartParams {
  double dx = 60, dy = 40, dz = 10;
  double fillet = 4;
  std::vector<std::array<double, 3>> holes;  // x, y, radius
  double cap_x0 = 5, cap_y0 = 5, cap_x = 40, cap_y = 25, cap_gap = 4;
  double cap_amplitude = 6;
  uint64_t cap_seed = 1;
};

TopoDS_Shape BuildFamilyPart(const FamilyPartParams& p);
// The block with its fillets and holes alone, without the cap.
TopoDS_Shape BuildFamilyBlock(const FamilyPartParams& p);

// Persistent names (truth files): "base", "moved", "mirror", "hole_added",
// "fillet_changed", "patch_deformed", "contains", "distractor".
enum class FamilyRelation {
  kBase,
  kMoved,
  kMirror,
  kHoleAdded,
  kFilletChanged,
  kPatchDeformed,
  kContains,
  kDistractor,
};
std::string FamilyRelationName(FamilyRelation r);

struct FamilyPart {
  std::string name;  // file stem, the part id with --part-id stem
  std::string base;  // the base part's name; empty for distractors
  FamilyRelation relation = FamilyRelation::kBase;
  // moved, mirror, contains: the isometry base -> this part.
  RigidTransform transform;
  TopoDS_Shape shape;
};

struct FamilyOptions {
  int32_t bases = 24;
  int32_t distractors = 48;
  uint64_t seed = 1;
};

// The whole set: per base, in this order, base, moved, mirror, hole_added,
// fillet_changed, patch_deformed, contains; then the distractors. Names
// "b07-moved", "d12" etc. Deterministic in the seed.
std::vector<FamilyPart> MakePartFamilies(const FamilyOptions& options);

}  // namespace isodex

#endif  // ISODEX_EVAL_MODELS_PART_FAMILIES_H_
