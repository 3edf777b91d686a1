#include "core/point_grid.h"

#include <cmath>

namespace isodex {

PointGrid::PointGrid(const std::vector<Vec3>& points, double cell,
                     const std::vector<int32_t>& ids)
    : points_(points), cell_(cell) {
  auto add = [&](int32_t i) {
    const Vec3& p = points_[i];
    cells_[KeyOf(Cell(p.x()), Cell(p.y()), Cell(p.z()))].push_back(i);
  };
  if (ids.empty()) {
    for (int32_t i = 0; i < static_cast<int32_t>(points_.size()); ++i) add(i);
  } else {
    for (int32_t i : ids) add(i);
  }
}

int64_t PointGrid::Cell(double c) const {
  return static_cast<int64_t>(std::floor(c / cell_));
}

PointGrid::Key PointGrid::KeyOf(int64_t x, int64_t y, int64_t z) const {
  // 21 bits per axis: cells far outside a model never collide in practice,
  // and a collision only costs extra distance checks, never a wrong answer.
  constexpr int64_t kMask = (int64_t{1} << 21) - 1;
  return ((x & kMask) << 42) | ((y & kMask) << 21) | (z & kMask);
}

void PointGrid::Within(const Vec3& p, double radius,
                       std::vector<int32_t>* out) const {
  out->clear();
  const int64_t r = static_cast<int64_t>(std::ceil(radius / cell_));
  const int64_t cx = Cell(p.x()), cy = Cell(p.y()), cz = Cell(p.z());
  const double r2 = radius * radius;
  for (int64_t x = cx - r; x <= cx + r; ++x)
    for (int64_t y = cy - r; y <= cy + r; ++y)
      for (int64_t z = cz - r; z <= cz + r; ++z) {
        auto it = cells_.find(KeyOf(x, y, z));
        if (it == cells_.end()) continue;
        for (int32_t i : it->second)
          if ((points_[i] - p).squaredNorm() <= r2) out->push_back(i);
      }
}

int32_t PointGrid::Nearest(const Vec3& p, double radius) const {
  const int64_t r = static_cast<int64_t>(std::ceil(radius / cell_));
  const int64_t cx = Cell(p.x()), cy = Cell(p.y()), cz = Cell(p.z());
  double best = radius * radius;
  int32_t best_id = -1;
  for (int64_t x = cx - r; x <= cx + r; ++x)
    for (int64_t y = cy - r; y <= cy + r; ++y)
      for (int64_t z = cz - r; z <= cz + r; ++z) {
        auto it = cells_.find(KeyOf(x, y, z));
        if (it == cells_.end()) continue;
        for (int32_t i : it->second) {
          const double d2 = (points_[i] - p).squaredNorm();
          if (d2 < best || (d2 == best && best_id >= 0 && i < best_id)) {
            best = d2;
            best_id = i;
          }
        }
      }
  return best_id;
}

}  // namespace isodex
