// A uniform grid over 3-D points for radius and nearest-point queries.
// Points spread over a box of few cells (the usual case: a part's net
// indexed at a few spacings) go into a dense grid, the ids of each cell
// contiguous and a row of cells along z one contiguous range; points spread
// over a box of far more cells than points fall back to a hash of occupied
// cells. Both give the same answers in the same order.
#ifndef ISODEX_CORE_POINT_GRID_H_
#define ISODEX_CORE_POINT_GRID_H_

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "core/geometry.h"

namespace isodex {

class PointGrid {
 public:
  // Indexes points[i] for every i in `ids` (all points when ids is empty) in
  // cubic cells of side `cell` (> 0). Keeps a reference to `points`: it must
  // outlive the grid.
  PointGrid(const std::vector<Vec3>& points, double cell,
            const std::vector<int32_t>& ids = {});

  // Ids of the indexed points within `radius` of p (radius <= cell gives the
  // cheapest query: 27 cells), by cell (x, then y, then z) and within a
  // cell in the order they were indexed.
  void Within(const Vec3& p, double radius, std::vector<int32_t>* out) const;
  // Nearest indexed point within `radius` of p, or -1; of several at the
  // same distance, the smallest id.
  int32_t Nearest(const Vec3& p, double radius) const;

  // True when the dense grid is used (for tests).
  bool dense() const { return !start_.empty(); }

 private:
  using Key = int64_t;
  Key KeyOf(int64_t x, int64_t y, int64_t z) const;
  int64_t Cell(double c) const;
  // Calls visit(id) for the points of the cells in [c - r, c + r]^3.
  template <typename Visit>
  void ForCells(const Vec3& p, int64_t r, Visit&& visit) const;

  const std::vector<Vec3>& points_;
  double cell_;
  // Dense: cells [lo_, lo_ + dims_) per axis, cell (x, y, z) at
  // ((x - lo_x) * dims_y + (y - lo_y)) * dims_z + (z - lo_z); its ids are
  // ids_[start_[c], start_[c + 1]).
  int64_t lo_[3] = {0, 0, 0}, dims_[3] = {0, 0, 0};
  std::vector<int32_t> start_, ids_;
  // Sparse: occupied cells.
  std::unordered_map<Key, std::vector<int32_t>> cells_;
};

}  // namespace isodex

#endif  // ISODEX_CORE_POINT_GRID_H_
