// A uniform-grid spatial index over 3-D points for fixed-radius and
// nearest-point queries at one length scale (the net spacing). Pure std.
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
  // cheapest query: 27 cells), in no particular order.
  void Within(const Vec3& p, double radius, std::vector<int32_t>* out) const;
  // Nearest indexed point within `radius` of p, or -1.
  int32_t Nearest(const Vec3& p, double radius) const;

 private:
  using Key = int64_t;
  Key KeyOf(int64_t x, int64_t y, int64_t z) const;
  int64_t Cell(double c) const;

  const std::vector<Vec3>& points_;
  double cell_;
  std::unordered_map<Key, std::vector<int32_t>> cells_;
};

}  // namespace isodex

#endif  // ISODEX_CORE_POINT_GRID_H_
