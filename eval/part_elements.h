// The detector's whole-part symmetry elements, compared with the symmetry
// labels (eval/symmetry_labels.h) by isodex evaluate-real (issue 14): which
// labelled mirror planes and rotation axes the detection has. Pure
// computation over Detection and label values.
#ifndef ISODEX_EVAL_PART_ELEMENTS_H_
#define ISODEX_EVAL_PART_ELEMENTS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/detection.h"
#include "core/part_symmetry.h"
#include "eval/symmetry_labels.h"

namespace isodex {

struct ElementMirror {
  Vec3 normal = Vec3::UnitZ();  // unit
  Vec3 point = Vec3::Zero();    // mm
};

struct ElementAxis {
  Vec3 direction = Vec3::UnitZ();  // unit
  Vec3 point = Vec3::Zero();       // mm
  int32_t order = 0;               // n of the rotations by 360/n; 0 when continuous
  bool continuous = false;
};

struct PartElements {
  std::vector<ElementMirror> mirrors;
  std::vector<ElementAxis> axes;
  // False when the closure exceeded its bound (generators that do not form
  // a finite group); the elements are then the generators and their
  // pairwise products only.
  bool closed = true;
};

// The elements of the group the detection's whole-part symmetries generate
// (IsWholePartSymmetry of `options`; rotations, mirrors and
// rotoreflections), so that what the summary's point group claims is
// counted (two mirrors imply their rotation, a 4-fold axis and one mirror
// the other three): each generator and product has its angle snapped to
// the nearest 360 k / n (n <= options.max_order) within the angle
// tolerance, products equal within 0.01 diagonal (over the part's box) are
// one, and the closure stops at 240 elements. A rotation axis's order is
// 360 degrees over its smallest angle. Continuous axes: revolution groups
// with a whole-part member or whose faces cover options.min_face_coverage
// of the area (as WholePartSymmetry takes them). `centroid` and `diagonal`
// (> 0) are the model's.
PartElements DetectedElements(const Detection& detection, const Vec3& centroid, double diagonal,
                              const PartSymmetryOptions& options = {});

// When a detected element is a labelled one.
struct ElementTolerances {
  // Mirror normals and axis directions within this angle (either sign).
  double angle_deg = 2.0;
  // Planes within this distance along the normal, axis lines within it of
  // each other near the centroid (both ways), as a fraction of the
  // diagonal.
  double distance = 0.005;
};

struct LabelRecall {
  int32_t mirrors = 0, mirrors_found = 0;
  int32_t axes = 0, axes_found = 0;  // continuous axes included
  std::vector<std::string> missed;   // one line per missed label
  int32_t labels() const { return mirrors + axes; }
  int32_t found() const { return mirrors_found + axes_found; }
};

// Which labelled mirrors and axes `found` has. A mirror: a detected mirror
// within the tolerances, or a detected continuous axis in its plane (every
// plane through such an axis is a mirror). An axis of order n: a detected
// axis on its line of order n; a continuous one: a detected continuous
// axis on its line. Lengths relative to labels.diagonal.
LabelRecall MatchLabels(const SymmetryLabels& labels, const PartElements& found,
                        const ElementTolerances& tolerances = {});

// The detection's whole-part symmetries (IsWholePartSymmetry), each marked
// when it is a generator of the summary's point group: what the labels'
// surface test measures (SymmetryCoverages).
struct WholePartClaim {
  int32_t symmetry_id = 0;
  IsometryClass cls = IsometryClass::kIdentity;
  double angle_deg = 0.0;
  RigidTransform transform;
  bool generator = false;
};
std::vector<WholePartClaim> WholePartClaims(const Detection& detection, const PartSymmetry& summary,
                                            const PartSymmetryOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_EVAL_PART_ELEMENTS_H_
