// Region growth over a sample net (internal to core/ validation): the
// surface test that accepts a point of net A under an isometry T when T(q)
// lies on net B's surface with agreeing normal, and the breadth-first
// growth of a patch from seed pairs (core/validation.h describes the
// method). Pure computation over SampleNet.
#ifndef ISODEX_CORE_GROWTH_H_
#define ISODEX_CORE_GROWTH_H_

#include <cmath>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "core/sample_net.h"
#include "core/validation.h"
#include "core/votes.h"

namespace isodex {

// State of a net point of A during one growth (Growth::state).
enum GrowthState : uint8_t { kUnvisited = 0, kAccepted = 1, kRejected = 2 };

// A seed pair oriented so that T maps a onto (near) b.
struct OrientedSeed {
  int32_t a = -1;
  int32_t b = -1;
  double residual = 0.0;  // |T(pa) - pb|
};

// Why a point of A was rejected.
enum class Rejection : uint8_t {
  kNone = 0,
  kOffSurface,  // no point of B within the match radius of T(q)
  kTurnedAway,  // points of B near, their normals off by over twice the
                // normal tolerance (another surface: an edge, a wall)
  kDeviation,   // the surface of B there, missed by a little: the height
                // or the normal (within twice its tolerance) off
};

// The match of one point of A under T, or b == -1 when it is rejected.
struct Match {
  int32_t b = -1;
  double deviation = 0.0;  // |height of T(q) above b's osculating quadric|
  Rejection rejection = Rejection::kNone;  // when b == -1
  // Whether two points of B were equally near (a tie, decided by
  // SurfaceTest::Test's preferred face). Without one, the test of q under
  // the same T gives the same match whatever face is preferred.
  bool tie = false;
};

// The surface of B near net point p, to second order: in p's frame
// (t1, t2, n) the height over the tangent plane is (k1 x1^2 + k2 x2^2) / 2
// (SamplePoint's curvature convention) and the normal tilts to
// n - k1 x1 t1 - k2 x2 t2.
struct LocalSurface {
  double height = 0.0;  // of x above the quadric, along n
  Vec3 normal;          // unit, of the quadric below x
};

LocalSurface SurfaceBelow(const SamplePoint& p, const Vec3& x);

// SurfaceBelow, or with `exact` the cylinder p's curvatures describe when
// they describe one, one principal curvature under 2% of the other
// (ValidationOptions::exact_surfaces): the height of x above it along its
// normal at the point nearest x, and that normal; the same as the
// quadric's to second order near p. Spheres keep the quadric: modelled
// exactly, a part that is one sphere lost its moved and mirrored copies.
// Every alignment's refinement turned 6-17 degrees off and was refused
// (ValidationOptions::max_rotation_drift_deg): exact sphere normals leave
// the rotations about the centre unconstrained, and the Gauss-Newton step
// of RefineOnSurface, barely damped, lets the curvatures' rounding turn
// it (the quadric's normals pin it).
LocalSurface SurfaceNear(const SamplePoint& p, const Vec3& x, bool exact);

// The points within radius r of a position, listed in one fixed order:
// bucketed in cubic cells of side 2 r (the layout this index had first),
// cells in lexicographic (x, y, z) order, ids increasing within a cell. The
// order matters only to ties between equally near points (SurfaceTest), and
// keeping it keeps every growth as it was.
//
// Two layouts give that order. A dense grid of cells of side r over the
// points' box, when it has at most kDenseCellsPerPoint cells per point (the
// net of a surface has a few per point): the ball meets 27 cells at most,
// three consecutive ones per (x, y) row, so a query reads 9 ranges and
// tests about half the points that the 8 cells of side 2 r hold; its few
// hits are then sorted by their cell of side 2 r and id. Otherwise (points
// scattered in a large box) a hash map of the cells of side 2 r, 8 lookups
// per query.
class BallIndex {
 public:
  static constexpr double kDenseCellsPerPoint = 64.0;

  // Keeps a reference to `points`. `max_dense_cells_per_point` bounds the
  // dense grid's size (0: always the hash map).
  BallIndex(const std::vector<Vec3>& points, double radius,
            double max_dense_cells_per_point = kDenseCellsPerPoint);

  // Whether the dense grid is used.
  bool dense() const { return dense_; }

  // The ids of the points within the radius of x, in the order above.
  // `scratch` (optional) is reused between calls by a caller that makes
  // many.
  void Within(const Vec3& x, std::vector<int32_t>* out,
              std::vector<uint64_t>* scratch = nullptr) const;

 private:
  // Cell of side 2 r (the order's) and of side r (the dense grid's).
  int64_t Cell(double c) const {
    return static_cast<int64_t>(std::floor(c / cell_));
  }
  int64_t Fine(double c) const {
    return static_cast<int64_t>(std::floor(c / radius_));
  }
  // 21 bits per axis; a collision only costs distance checks.
  static int64_t Key(int64_t x, int64_t y, int64_t z) {
    constexpr int64_t kMask = (int64_t{1} << 21) - 1;
    return ((x & kMask) << 42) | ((y & kMask) << 21) | (z & kMask);
  }
  void BuildDense();
  void BuildHashed();
  void KeepSortedPositions();
  void Scan(int32_t begin, int32_t end, const Vec3& x,
            std::vector<int32_t>* out) const;
  void ScanKeys(int32_t begin, int32_t end, const Vec3& x,
                std::vector<uint64_t>* out) const;

  const std::vector<Vec3>& points_;
  double radius_;
  double cell_;
  bool dense_ = false;
  // Dense: the fine cells' range, and cell c holds order_[start_[c],
  // start_[c + 1]); coarse_ ranks each point's cell of side 2 r (while
  // building), and key_[n] is (rank << 32 | id) of order_[n]: the listing
  // order as one integer, read in step with sorted_.
  int64_t lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0}, size_[3] = {0, 0, 0};
  std::vector<int32_t> start_;
  std::vector<int64_t> coarse_;
  std::vector<uint64_t> key_;
  // Hashed: cells of side 2 r.
  std::unordered_map<int64_t, std::pair<int32_t, int32_t>> cells_;
  std::vector<int32_t> order_;  // point ids, cell by cell
  std::vector<Vec3> sorted_;    // their positions, in that order
};

// The acceptance test of ValidationOptions against net B, through a grid
// index over B's positions. Keeps references to both nets.
class SurfaceTest {
 public:
  SurfaceTest(const SampleNet& a, const SampleNet& b,
              const ValidationOptions& options);
  ~SurfaceTest();

  // The nearest point p of B within the match radius of T(q) whose local
  // surface passes T(q) closely, with a normal agreeing with R n_q. Points
  // equally near (the copies of one edge point on the faces that share the
  // edge) are ties: one on `preferred_face`, if any, wins, otherwise the
  // lowest index.
  Match Test(const RigidTransform& t, int32_t q, int32_t preferred_face = -1);

  // T(q) moved along its match's normal onto the match's local surface.
  Vec3 Foot(const RigidTransform& t, int32_t q, int32_t match) const;

  // The local surface of B's point `match` below x (SurfaceNear under the
  // options' exact_surfaces).
  LocalSurface Surface(int32_t match, const Vec3& x) const;

 private:
  // Whether p beats `current` as a tie.
  bool Preferred(int32_t p, int32_t current, int32_t preferred_face) const;

  const SampleNet& a_;
  const SampleNet& b_;
  double radius_ = 0.0;
  double height_tolerance_ = 0.0;
  double cos_normal_ = 1.0;
  double cos_twice_normal_ = 1.0;
  double tie_ = 0.0;  // distances this close are ties
  bool exact_ = false;  // ValidationOptions::exact_surfaces
  std::vector<Vec3> positions_;
  std::unique_ptr<BallIndex> index_;  // over positions_
  std::vector<int32_t> near_;        // scratch
  std::vector<uint64_t> near_keys_;  // scratch of BallIndex::Within
};

// The result of one growth: accepted points of A in growth order, their
// matches, and the per-point state.
struct Growth {
  std::vector<int32_t> points;
  std::vector<Match> matches;
  std::vector<uint8_t> state;  // per point of A
  // Rejected points (the growth's frontier), and those of them rejected
  // for missing the surface by a little (Rejection::kDeviation).
  int64_t rejected = 0;
  int64_t rejected_by_deviation = 0;
  int64_t tests() const { return static_cast<int64_t>(points.size()) + rejected; }
};

// The patch of A that T maps onto B: breadth-first from each unused seed
// in order (at most options.max_seeds of them) over A's links, by
// `test`. With `skip_mirrored_seeds` (an involution within one net) a seed
// whose pair is already covered the other way round is skipped.
Growth Grow(const SampleNet& a, const SampleNet& b, SurfaceTest& test,
            const RigidTransform& t, const std::vector<OrientedSeed>& seeds,
            bool skip_mirrored_seeds, const ValidationOptions& options);

// Orients each vote so that T maps its a onto its b (swapping when the
// nets are the same and T maps b onto a better), keeps those that map
// within `radius`, best first.
std::vector<OrientedSeed> OrientSeeds(const SampleNet& a, const SampleNet& b,
                                      const RigidTransform& t,
                                      const std::vector<Vote>& votes,
                                      double radius);

// RMS of a growth's deviations (0 when empty).
double Rms(const Growth& g);

}  // namespace isodex

#endif  // ISODEX_CORE_GROWTH_H_
