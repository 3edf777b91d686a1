// Ground-truth labels of a model's global (whole-part) symmetry that do not
// use the detector (issue 14, item 2(b)): candidate mirror planes and
// rotation axes through the area centroid, each tested directly on the
// area-weighted surface samples, and the point group named from the kept
// elements by core/part_symmetry.h's rule. Pure computation over a
// SampleNet and a ModelInfo (eval/label_model.h reads and samples a file).
#ifndef ISODEX_EVAL_SYMMETRY_LABELS_H_
#define ISODEX_EVAL_SYMMETRY_LABELS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/model_info.h"
#include "core/sample_net.h"

namespace isodex {

struct LabelOptions {
  // An element is kept when it maps at least this fraction of the sample
  // area onto the surface. Default 0.95: a feature smaller than 5% of the
  // area (a pin-1 dimple, a one-sided chamfer) does not break a symmetry
  // by its area (but may by its moment: see `refine`); the detector's
  // whole-part rule (PartSymmetryOptions) asks for 0.985.
  double min_coverage = 0.95;
  // A mapped sample is on the surface when it lies within this times the
  // model's bounding-box diagonal of the surface, measured against the
  // second-order patches (tangent plane plus principal curvatures) of the
  // samples near it. Default 0.002. A plain distance to the nearest sample
  // would not do: at the default density the samples are ~h = sqrt(area /
  // 30,000) apart, several times this tolerance.
  double distance_tolerance = 0.002;
  // The mapped normal must be within this angle (degrees, either sign: the
  // faces of a read model need not be oriented consistently) of the
  // patch's normal at the foot point. Default 30.
  double normal_tolerance_deg = 30.0;
  // Rotations by 360/k degrees are tried for k = 2..max_tested_order on
  // every candidate axis; beyond it, multiples of the largest order that
  // passed and orders implied by pairs of kept mirrors (n up to max_order).
  int32_t max_tested_order = 12;
  int32_t max_order = 64;
  // Candidate directions closer than this (degrees, either sign) are one.
  double dedup_angle_deg = 0.5;
  // Kept mirrors (axes) closer than this are one element, the best of
  // them kept (coverage; for axes continuous, then order, first). Default
  // 2: on a small or nearly round part a plane half a degree off the true
  // one passes the distance tolerance too; distinct planes of D_nh are
  // 180/n degrees apart (2.8 at max_order 64).
  double merge_angle_deg = 2.0;
  // Face directions (planar normals, axes of revolution surfaces) kept as
  // candidates, largest area first; pairwise cross products and bisectors
  // are formed among the first `pair_directions` of them (with the
  // principal axes). Bounds the candidate set to a few hundred directions.
  int32_t max_face_directions = 64;
  int32_t pair_directions = 10;
  // Elements pass through the area centroid (default): a feature that
  // breaks a symmetry also pulls the centroid off the element of the rest,
  // by its area fraction times its distance, so a missing bolt hole (2.7%
  // of a flange's area, 28 mm out) breaks D_6h although it is below
  // 1 - min_coverage, and a pin-1 dimple does not. With `refine`, an
  // element that fails through the centroid but maps at least
  // min_coverage - 0.1 of a 128-sample prefix within 10 tolerances is
  // tested once more about a refined point (Gauss-Newton on the
  // point-to-surface residuals, moving at most (1 - min_coverage) *
  // diagonal): area alone then decides, and that flange is D_6h.
  bool refine = false;
  // Seed of the order in which samples are visited (a test stops as soon
  // as the area that failed exceeds 1 - min_coverage).
  uint64_t seed = 1;
  // Record every test with its exact coverage in SymmetryLabels::tests
  // (no early stop: much slower). For inspecting a label by hand: the kept
  // elements are the passing tests less those merged (merge_angle_deg) or
  // dropped to make the kept elements a group.
  bool record_tests = false;
};

struct LabelMirror {
  Vec3 normal = Vec3::UnitZ();  // unit, CanonicalDirection
  Vec3 point = Vec3::Zero();    // of the plane, nearest the centroid (mm)
  double coverage = 0.0;        // area fraction mapped onto the surface
};

// A rotation axis: the rotations by multiples of 360/order degrees map the
// part onto itself (order >= 2; the largest order that passed); continuous:
// every rotation (order 0). For a rotoreflection axis S_order: the rotation
// by 360/order then the mirror perpendicular to the axis.
struct LabelAxis {
  Vec3 direction = Vec3::UnitZ();  // unit, CanonicalDirection
  Vec3 point = Vec3::Zero();       // of the axis, nearest the centroid (mm)
  int32_t order = 2;
  bool continuous = false;
  double coverage = 0.0;  // of the rotation by 360/order (15 degrees if continuous)
};

// One tested element (LabelOptions::record_tests).
struct LabelTest {
  // "mirror", "rotation", "rotoreflection", "inversion", "product" (of
  // two kept elements, when the group check needs it).
  std::string kind;
  Vec3 direction = Vec3::UnitZ();  // normal or axis
  double angle_deg = 0.0;          // rotation angle; 0 for mirror/inversion
  Vec3 point = Vec3::Zero();       // tested about it (refined when that did better)
  double coverage = 0.0;
};

// The labels. Elements are tested through `centroid`; with
// LabelOptions::refine one that passes only about a nearby point carries
// that point. With a
// continuous axis, the mirrors containing it and the half-turns
// perpendicular to it are implied and not listed (as in MechanicalTruth).
struct SymmetryLabels {
  std::string model;                // the file, when read from one
  std::string schoenflies = "C_1";  // part_symmetry.h naming
  std::vector<LabelMirror> mirrors;
  std::vector<LabelAxis> axes;             // order >= 2 or continuous
  std::vector<LabelAxis> rotoreflections;  // S_2n, n >= 2 (order = 2n)
  bool inversion = false;
  double inversion_coverage = 0.0;
  Vec3 inversion_point = Vec3::Zero();  // the centre of the inversion tested (mm)
  Vec3 centroid = Vec3::Zero();         // mm
  double diagonal = 0.0;                // mm
  // The thresholds the labels were made with.
  double min_coverage = 0.0;
  double distance_tolerance = 0.0;
  int32_t samples = 0;           // net points used
  int32_t candidates = 0;        // candidate directions tried
  std::vector<LabelTest> tests;  // record_tests only; not serialised
};

// Labels the symmetry of the surface sampled by `net` (points with area,
// normal, principal frame and curvatures; mm) of the model `info`
// (centroid, diagonal, faces' surface types and axes): candidate
// directions (eval/symmetry_candidates.h) tested as mirror normals and
// rotation axes, the kept elements closed over composition, nearby ones
// merged, and the weakest dropped until the rest form a group; then the
// inversion and rotoreflections; the point group named by
// WholePartSymmetry. docs/symmetry_labels.md has the details.
// Deterministic in options.seed; unit independent (every length is
// relative to the diagonal). An empty net gives C_1 with no element.
SymmetryLabels LabelSymmetry(const SampleNet& net, const ModelInfo& info,
                             const LabelOptions& options = {});

// The fraction of the sample area that `t` maps onto the surface (the
// test LabelSymmetry applies, without its early stop). For inspection and
// tests; builds its own index of the net.
double SymmetryCoverage(const SampleNet& net, const ModelInfo& info, const RigidTransform& t,
                        const LabelOptions& options = {});

// SymmetryCoverage of each of `transforms` (mm, in the model's frame), in
// order, over one index of the net: how much of the surface another
// method's whole-part symmetry (the detector's) maps onto itself by the
// labels' own test. All 0 for an empty net.
std::vector<double> SymmetryCoverages(const SampleNet& net, const ModelInfo& info,
                                      const std::vector<RigidTransform>& transforms,
                                      const LabelOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_EVAL_SYMMETRY_LABELS_H_
