// Ground-truth scenes for the evaluation (issue: detection II, section 5):
// free-form B-spline patches (some made of several sewn faces) with
// mirrored, rotated (n copies), translated (linear patterns), screwed,
// glided and rotoreflected copies, in random poses, copies
// re-parameterised, exact or smoothly deformed; and negatives with nothing to find.
#ifndef ISODEX_EVAL_MODELS_TRUTH_SCENES_H_
#define ISODEX_EVAL_MODELS_TRUTH_SCENES_H_

#include <TopoDS_Shape.hxx>

#include <cstdint>
#include <string>
#include <vector>

#include "core/isometry.h"

namespace isodex {

// One true symmetry: `transform` maps the faces `faces_a` onto `faces_b`
// (equal counts, in corresponding order); `coverage` is the area of their
// union over the scene's area (all copies have the same area).
struct TrueSymmetry {
  IsometryClass cls = IsometryClass::kIdentity;
  RigidTransform transform;
  std::vector<int32_t> faces_a, faces_b;
  double coverage = 0.0;
};

struct TruthScene {
  std::string name;     // unique, file-name safe
  std::string family;   // mirror, rotation, translation, screw, glide,
                        // rotoreflection, negative
  bool approximate = false;  // copies perturbed by a fraction of a percent
  bool flipped = false;      // copies with their normals the other way
  // Written as STEP (and so read back through OpenCASCADE's STEP
  // translator) instead of BREP: the flipped copies through a STEP round
  // trip (issue 14, item 3).
  bool step = false;
  TopoDS_Shape shape;
  std::vector<TrueSymmetry> symmetries;
};

struct SceneOptions {
  uint64_t seed = 1;
  bool exact = true;        // include exact scenes
  bool approximate = true;  // include perturbed copies
  bool negatives = true;    // include scenes with nothing to find
  // Include exact scenes whose copies have their normals the other way
  // (issue 14, item 3): copy k > 0 is reversed (TopoDS Reversed), or, for
  // single faces, every other copy has its surface's u reversed instead
  // (Geom UReverse without reversing the face). Named "-flipped".
  bool flipped = true;
  // Include flipped scenes of their own patches written as STEP: named
  // "-flipstep".
  bool flipped_step = true;
  // Amplitude of the smooth deformation of approximate copies (a sine field
  // along the patch's height axis), as a fraction of the patch size.
  // Default 0.002 (0.2 %).
  double perturbation = 0.002;
};

// The evaluation set: one scene per family and variant, deterministic in
// the seed.
std::vector<TruthScene> MakeTruthScenes(const SceneOptions& options);

// The truth as JSON text (schema isodex.truth/1): classes, 3x4 matrices,
// faces, coverage.
std::string TruthJson(const TruthScene& scene);

}  // namespace isodex

#endif  // ISODEX_EVAL_MODELS_TRUTH_SCENES_H_
