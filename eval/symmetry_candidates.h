// Candidate directions for the symmetry labels (eval/symmetry_labels.h):
// mirror normals and rotation axes through the area centroid, proposed by
// the faces and the area inertia of a sampled model. Pure computation.
#ifndef ISODEX_EVAL_SYMMETRY_CANDIDATES_H_
#define ISODEX_EVAL_SYMMETRY_CANDIDATES_H_

#include <cstdint>
#include <vector>

#include "core/geometry.h"
#include "core/model_info.h"
#include "core/sample_net.h"
#include "eval/symmetry_labels.h"

namespace isodex {

// Unsigned unit directions, deduplicated within an angle: d and -d, and
// directions closer than the angle, are one (the first added represents
// it, in CanonicalDirection's sign). Each carries a weight (the area that
// proposed it).
class DirectionSet {
 public:
  explicit DirectionSet(double dedup_deg);

  // Index of d's direction, added when new, its weight increased by
  // `weight` otherwise; -1 for a (near) zero vector.
  int32_t Add(const Vec3& d, double weight = 0.0);
  // Index of d's direction, or -1 when it is not in the set.
  int32_t Find(const Vec3& d) const;
  // The directions, heaviest first (ties: first added first).
  std::vector<Vec3> ByWeight() const;
  const std::vector<Vec3>& dirs() const { return dirs_; }

 private:
  double cos_;
  std::vector<Vec3> dirs_;
  std::vector<double> weights_;
};

// The candidates, deduplicated within options.dedup_angle_deg, exact
// (B-rep) directions first: normals of planar faces (their samples' mean
// normal), axes of revolution surfaces and extrusion directions; the
// directions from the centroid to off-centre axes of revolution (a bolt
// hole's axis lies in a mirror plane of a flange) and to face centroids
// farther than 1% of the diagonal; all weighted by face area, the first
// options.max_face_directions kept. Then the principal axes of the area
// inertia of the samples about info.centroid; cross products, sums and
// differences (bisectors) of pairs among the first
// options.pair_directions of those and the principal axes; cross products
// of the principal axes and the three heaviest face directions with every
// face direction. Products of (nearly) parallel directions are skipped.
std::vector<Vec3> CandidateDirections(const SampleNet& net, const ModelInfo& info,
                                      const LabelOptions& options);

}  // namespace isodex

#endif  // ISODEX_EVAL_SYMMETRY_CANDIDATES_H_
