// The whole intra-model detection pipeline (method.md sections 3-8): votes
// from oriented pairs, clustering per isometry class (or the 6-D mean-shift
// baseline), validation by region growing, merging, symmetry groups.
// Pure computation over the sample net.
#ifndef ISODEX_CORE_DETECT_H_
#define ISODEX_CORE_DETECT_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/boundary_votes.h"
#include "core/detection.h"
#include "core/face_hypotheses.h"
#include "core/mean_shift.h"
#include "core/model_info.h"
#include "core/sample_net.h"
#include "core/spectral_clustering.h"
#include "core/symmetry_completion.h"
#include "core/symmetry_groups.h"
#include "core/validation.h"
#include "core/votes.h"

namespace isodex {

enum class ClusteringMethod {
  // The paper: spectral clustering of each isometry class in its own space.
  kSpectral,
  // The baseline the paper improves on (Mitra et al. 2006): every vote in
  // one 6-D space (rotation vector of det(R) R over pi, translation over
  // the diagonal), mean-shift.
  kMeanShift6D,
};

struct DetectOptions {
  VoteOptions votes;
  // OUR extensions (method.md "Boundary votes", "Whole-part hypotheses"):
  // votes from pairs of boundary samples, clustered with the others; and
  // whole-part hypotheses from face signatures, validated ahead of the
  // clusters. Off: the paper's pipeline.
  bool boundary_votes = true;
  BoundaryVoteOptions boundary;
  FaceHypothesisOptions hypotheses;
  ClusteringMethod clustering = ClusteringMethod::kSpectral;
  SpectralOptions spectral;
  // Bandwidth of the 6-D mean shift, in its normalised units. Default 0.03
  // (about 5 degrees of rotation, 3% of the diagonal of translation).
  double meanshift_bandwidth = 0.03;
  // A class with more votes is subsampled (seeded) to this many before
  // clustering; the cluster members found are still validated against all
  // votes of the class. Default 20,000 keeps clustering to seconds.
  int32_t max_votes_per_class = 20000;
  // Clusters validated per class at most, largest first.
  int32_t max_clusters_per_class = 24;
  ValidationOptions validation;
  // Near-whole-part symmetries grown again over the faces their growth
  // missed (core/symmetry_completion.h; ours).
  bool complete_symmetries = true;
  CompletionOptions completion;
  // A symmetry must move its patch: the mean displacement |T(q) - q| of the
  // points of patch_a must be at least min_motion times their RMS distance
  // from their centroid. A smooth patch maps onto itself within the
  // validation tolerances under small slides and tilts (a few degrees, a few
  // h); those are not symmetries. Default 0.2 (a cyclic group up to order
  // ~30 still passes: its smallest rotation moves a ring by 2 sin(pi/n) of
  // its radius). For a reflection the RMS distance is measured along its
  // normal (our change, issue 9: the mid-plane mirror of a thin washer).
  double min_motion = 0.2;
  // Votes that are self-maps of a continuous family (IsContinuousSelfMap,
  // from ModelInfo::faces) are dropped before clustering (issue 9; our
  // extension). Off: the paper's pipeline.
  bool drop_continuous_votes = true;
  ContinuousVoteOptions continuous;
  GroupOptions groups;
  uint64_t seed = 1;
};

// What detection saw on the way, for evaluation and debugging.
struct DetectTrace {
  std::vector<Vote> votes;
  // Per vote: the index of its cluster among all clusters of all classes
  // (in the order validated), or -1 for noise or an unclustered vote.
  std::vector<int32_t> cluster_of_vote;
  // Votes dropped as continuous self-maps (not in `votes`).
  int32_t continuous_votes_dropped = 0;
};

// Detects the symmetries of one sampled model. `info` gives its centroid,
// box and area. Fails only on invalid options; a model without
// non-umbilic points yields an empty detection.
absl::StatusOr<Detection> DetectSymmetries(const SampleNet& net, const ModelInfo& info,
                                           const DetectOptions& options,
                                           DetectTrace* trace = nullptr);

}  // namespace isodex

#endif  // ISODEX_CORE_DETECT_H_
