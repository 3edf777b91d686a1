// The result of detection on one model (method.md sections 6-8): the
// isometry classes with their clusters, the validated symmetries with their
// patches, and the symmetry groups. Plain values: stored by storage/,
// written as isodex.detect/1 JSON, served over gRPC.
#ifndef ISODEX_CORE_DETECTION_H_
#define ISODEX_CORE_DETECTION_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"

namespace isodex {

// One side of a symmetry: a set of net points, hence faces and area.
struct Patch {
  std::vector<int32_t> faces;  // sorted face indices touched by the patch
  double area = 0.0;           // mm^2, sum of the net points' areas
  int32_t points = 0;          // number of net points
};

// One validated symmetry: `transform` maps patch_a onto patch_b.
struct Symmetry {
  int32_t id = 0;
  IsometryParams params;     // canonical parameters of `transform`
  RigidTransform transform;  // refined by a least-squares fit
  Patch patch_a, patch_b;
  int32_t support = 0;        // votes of the cluster that validated
  double rms_deviation = 0.0; // mm, over the accepted correspondences
  double coverage = 0.0;      // area(patch_a U patch_b) / model area
};

// Persistent values: do not renumber.
enum class GroupType : int {
  kMirror = 0,         // a single mirror plane (order 2)
  kCyclic = 1,         // rotations about one axis by multiples of 360/n
  kDihedral = 2,       // C_n plus mirror planes containing the axis or
                       // 2-fold axes perpendicular to it
  kLinearPattern = 3,  // translations by multiples of one step
  kRevolution = 4,     // continuous rotation about an axis
  kExtrusion = 5,      // continuous translation along a direction
};
// "mirror", "cyclic", "dihedral", "linear_pattern", "revolution",
// "extrusion".
std::string_view GroupTypeName(GroupType t);

struct SymmetryGroup {
  GroupType type = GroupType::kMirror;
  int32_t order = 2;             // n of C_n / D_n; count of a linear pattern
  std::vector<int32_t> members;  // Symmetry ids
  Vec3 axis_point = Vec3::Zero();      // cyclic, dihedral, revolution
  Vec3 axis_direction = Vec3::UnitZ(); // cyclic, dihedral, revolution, extrusion
  Vec3 step = Vec3::Zero();            // linear pattern: one step
  // Continuous groups found from the faces' own invariance (a revolution:
  // the faces mapped onto themselves by every rotation about the axis; an
  // extrusion: by every translation along the direction), sorted face
  // indices. Empty for groups made of validated symmetries only.
  std::vector<int32_t> faces;
  // Fraction of the model's area the group covers: the area of `faces`
  // for a continuous group, the largest member coverage otherwise. 0 when
  // not computed (stores of schema version 1).
  double coverage = 0.0;
};

// One cluster of one isometry class, before or after validation.
struct ClusterSummary {
  IsometryParams representative;  // medoid vote (refined when validated)
  int32_t size = 0;               // votes in the cluster
  double spread = 0.0;            // mean isometry distance to the medoid
  int32_t symmetry = -1;          // id of the symmetry it validated into, or -1
};

struct ClassClusters {
  IsometryClass cls = IsometryClass::kIdentity;
  int32_t votes = 0;   // votes of this class
  int32_t noise = 0;   // votes labelled noise by the clustering
  std::vector<ClusterSummary> clusters;
};

struct StageTimings {
  double read_ms = 0, sample_ms = 0, pair_ms = 0, cluster_ms = 0, validate_ms = 0,
         total_ms = 0;
};

struct Detection {
  std::vector<ClassClusters> classes;  // one entry per class that had votes
  std::vector<Symmetry> symmetries;    // ids 0..n-1 in this order
  std::vector<SymmetryGroup> groups;
  StageTimings timings;
  // Validation's work budget ran out: smaller clusters were not validated
  // (ValidationOptions::max_tests_per_point). Not stored by the indexer.
  bool validation_truncated = false;
  int32_t net_points = 0;
  int32_t pairing_points = 0;
  double spacing = 0.0;
  uint64_t seed = 0;
};

}  // namespace isodex

#endif  // ISODEX_CORE_DETECTION_H_
