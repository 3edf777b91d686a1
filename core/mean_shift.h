// Mean-shift clustering of votes in one Euclidean transformation space: the
// baseline of Mitra, Guibas, Pauly 2006 ("Partial and approximate symmetry
// detection for 3D geometry"), who cluster all votes together in a 6-D space
// (rotation as 3 numbers, translation as 3). method.md section 6 keeps it to
// compare with the per-class spectral clustering (core/spectral_clustering.h)
// on the same votes. Pure computation over Eigen and std types.
//
// The method: from each seed, repeat x <- sum_j w_j K(x - x_j) x_j /
// sum_j w_j K(x - x_j) until the step is below tolerance * bandwidth; the
// fixed point is a mode of the kernel density. Modes closer than
// merge_radius are merged (denser mode first). An item takes the mode its
// seed reached. A mode is reported as a cluster when it collects at least
// min_cluster_size items and its kernel density is at least min_contrast
// times that of a uniform spread of all items over the domain (by default
// their bounding box; padded by one bandwidth on each side), and a kernel
// mass of at least min_mode_mass; the other items are noise (-1), and so are
// the items of a reported basin whose own density is too low (see
// min_item_contrast).
// Unlike the spectral method, the bandwidth is a free parameter that the
// caller must tune to the data (the paper's point against this baseline).
//
// Cost: one k-d tree (FLANN) radius query per seed and iteration; each costs
// the number of items within the kernel support, so dense clumps of many
// thousands of items are slow unless bin seeding is used. Deterministic.
#ifndef ISODEX_CORE_MEAN_SHIFT_H_
#define ISODEX_CORE_MEAN_SHIFT_H_

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "core/clustering.h"

namespace isodex {

enum class MeanShiftKernel {
  // exp(-r^2 / (2 h^2)), truncated at r = 3 h.
  kGaussian,
  // 1 for r <= h, else 0.
  kFlat,
};

struct MeanShiftOptions {
  // h, in the units of the points (> 0, required). Gaussian: the kernel's
  // standard deviation; flat: its radius. Too small splits clusters and
  // lets noise form modes; too large merges distinct symmetries.
  double bandwidth = 0.0;
  MeanShiftKernel kernel = MeanShiftKernel::kGaussian;
  // Mean-shift steps per seed at most.
  int max_iterations = 100;
  // Converged when a step moves less than tolerance * bandwidth.
  double tolerance = 1e-3;
  // Modes closer than this merge; <= 0 means bandwidth / 2.
  double merge_radius = 0.0;
  // 0: every item is a seed (exact basins). > 0: one seed per occupied cell
  // of a grid of this side (the cell's weighted mean), all items of the cell
  // take its mode, and a trajectory entering a cell that an earlier one
  // crossed stops and takes that one's mode. Much faster on dense clumps;
  // basins blur at the cell scale. A side of bandwidth / 2 is a common
  // choice.
  double seed_bin_size = 0.0;
  // Smallest reported cluster, in items (>= 1).
  int min_cluster_size = 5;
  // Reported modes have a kernel density >= min_contrast times the uniform
  // density (see above). Uniform noise gives modes of contrast ~1-2 when the
  // kernel holds several items; see min_mode_mass for when it does not.
  double min_contrast = 5.0;
  // ... and a kernel mass sum_j w_j K(mode - x_j) >= min_mode_mass: with a
  // small bandwidth a lone item is itself a mode of mass 1 and of high
  // contrast.
  double min_mode_mass = 5.0;
  // Items whose own kernel density (themselves excluded; with bin seeding,
  // the density at their cell's mean) is below min_item_contrast times the
  // uniform density are noise even inside the basin of a reported mode:
  // basins tile the whole space, so without this scattered items far from a
  // clump would join it. 0 keeps whole basins.
  double min_item_contrast = 1.0;
  // The space the points live in, for the uniform density: per coordinate
  // lower and upper bounds (both empty, or both of the points' dimension).
  // Empty: the points' bounding box. Without it, a set holding nothing but
  // one clump has the clump's own box, so the clump looks uniform.
  Eigen::VectorXd domain_min;
  Eigen::VectorXd domain_max;
};

// Clusters `points` (all of one dimension >= 1). `weights` is empty (all 1)
// or one weight > 0 per point. Cluster::density is the mode's contrast,
// Cluster::medoid the member nearest the mode, Cluster::spread the members'
// mean Euclidean distance to the medoid. Clustering::scale is the bandwidth;
// Clustering::block_ratio is not computed (0).
// InvalidArgument on bandwidth <= 0, points of unequal or zero dimension,
// a wrong weight count or a weight <= 0, a domain of the wrong dimension or
// with min > max, or other options out of range.
// Fewer than min_cluster_size points give no cluster.
absl::StatusOr<Clustering> MeanShiftClusters(
    const std::vector<Eigen::VectorXd>& points,
    const std::vector<double>& weights, const MeanShiftOptions& options);

// Unweighted.
absl::StatusOr<Clustering> MeanShiftClusters(
    const std::vector<Eigen::VectorXd>& points,
    const MeanShiftOptions& options);

}  // namespace isodex

#endif  // ISODEX_CORE_MEAN_SHIFT_H_
