#include "core/point_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace isodex {
namespace {

// A dense grid is used while it has at most this many cells per indexed
// point (and at least a small fixed budget): beyond, most cells are empty
// and the hash of occupied cells is smaller.
constexpr double kDenseCellsPerPoint = 8.0;
constexpr double kDenseMinCells = 1 << 15;

}  // namespace

PointGrid::PointGrid(const std::vector<Vec3>& points, double cell,
                     const std::vector<int32_t>& ids)
    : points_(points), cell_(cell) {
  std::vector<int32_t> all;
  if (ids.empty()) {
    all.resize(points_.size());
    for (int32_t i = 0; i < static_cast<int32_t>(points_.size()); ++i) all[i] = i;
  }
  const std::vector<int32_t>& use = ids.empty() ? all : ids;
  if (use.empty()) return;
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<int64_t>::max();
    hi[a] = std::numeric_limits<int64_t>::min();
  }
  for (int32_t i : use)
    for (int a = 0; a < 3; ++a) {
      const int64_t c = Cell(points_[i][a]);
      lo[a] = std::min(lo[a], c);
      hi[a] = std::max(hi[a], c);
    }
  double cells = 1.0;
  for (int a = 0; a < 3; ++a) cells *= static_cast<double>(hi[a] - lo[a]) + 1.0;
  if (cells > std::max(kDenseMinCells, kDenseCellsPerPoint * static_cast<double>(use.size()))) {
    for (int32_t i : use) {
      const Vec3& p = points_[i];
      cells_[KeyOf(Cell(p.x()), Cell(p.y()), Cell(p.z()))].push_back(i);
    }
    return;
  }
  for (int a = 0; a < 3; ++a) {
    lo_[a] = lo[a];
    dims_[a] = hi[a] - lo[a] + 1;
  }
  const size_t n = static_cast<size_t>(cells);
  std::vector<int32_t> of(use.size());
  start_.assign(n + 1, 0);
  for (size_t k = 0; k < use.size(); ++k) {
    const Vec3& p = points_[use[k]];
    of[k] = static_cast<int32_t>(((Cell(p.x()) - lo_[0]) * dims_[1] + (Cell(p.y()) - lo_[1])) *
                                     dims_[2] +
                                 (Cell(p.z()) - lo_[2]));
    ++start_[of[k] + 1];
  }
  for (size_t c = 0; c < n; ++c) start_[c + 1] += start_[c];
  ids_.resize(use.size());
  std::vector<int32_t> next(start_.begin(), start_.end() - 1);
  for (size_t k = 0; k < use.size(); ++k) ids_[next[of[k]]++] = use[k];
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

template <typename Visit>
void PointGrid::ForCells(const Vec3& p, int64_t r, Visit&& visit) const {
  const int64_t cx = Cell(p.x()), cy = Cell(p.y()), cz = Cell(p.z());
  if (start_.empty()) {
    for (int64_t x = cx - r; x <= cx + r; ++x)
      for (int64_t y = cy - r; y <= cy + r; ++y)
        for (int64_t z = cz - r; z <= cz + r; ++z) {
          auto it = cells_.find(KeyOf(x, y, z));
          if (it == cells_.end()) continue;
          for (int32_t i : it->second) visit(i);
        }
    return;
  }
  const int64_t x0 = std::max(cx - r, lo_[0]), x1 = std::min(cx + r, lo_[0] + dims_[0] - 1);
  const int64_t y0 = std::max(cy - r, lo_[1]), y1 = std::min(cy + r, lo_[1] + dims_[1] - 1);
  const int64_t z0 = std::max(cz - r, lo_[2]), z1 = std::min(cz + r, lo_[2] + dims_[2] - 1);
  if (z0 > z1) return;
  for (int64_t x = x0; x <= x1; ++x)
    for (int64_t y = y0; y <= y1; ++y) {
      const int64_t row = ((x - lo_[0]) * dims_[1] + (y - lo_[1])) * dims_[2] - lo_[2];
      const int32_t end = start_[row + z1 + 1];
      for (int32_t k = start_[row + z0]; k < end; ++k) visit(ids_[k]);
    }
}

void PointGrid::Within(const Vec3& p, double radius,
                       std::vector<int32_t>* out) const {
  out->clear();
  const int64_t r = static_cast<int64_t>(std::ceil(radius / cell_));
  const double r2 = radius * radius;
  ForCells(p, r, [&](int32_t i) {
    if ((points_[i] - p).squaredNorm() <= r2) out->push_back(i);
  });
}

int32_t PointGrid::Nearest(const Vec3& p, double radius) const {
  const int64_t r = static_cast<int64_t>(std::ceil(radius / cell_));
  double best = radius * radius;
  int32_t best_id = -1;
  ForCells(p, r, [&](int32_t i) {
    const double d2 = (points_[i] - p).squaredNorm();
    if (d2 < best || (d2 == best && best_id >= 0 && i < best_id)) {
      best = d2;
      best_id = i;
    }
  });
  return best_id;
}

}  // namespace isodex
