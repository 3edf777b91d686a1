#include "core/sample_net.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/point_grid.h"

namespace isodex {

SampleNet AssembleNet(
    const std::vector<FaceGrid>& grids,
    const std::vector<std::pair<int32_t, int32_t>>& adjacent_faces,
    double spacing, double link_radius) {
  SampleNet net;
  net.spacing = spacing;
  int32_t max_face = -1;
  for (const FaceGrid& g : grids) max_face = std::max(max_face, g.face);
  net.face_first.assign(max_face + 1, 0);
  net.face_count.assign(max_face + 1, 0);

  // Keep inside cells; remember each cell's point id (-1 when dropped).
  size_t total = 0;
  for (const FaceGrid& g : grids)
    for (uint8_t in : g.inside) total += in;
  net.points.reserve(total);
  std::vector<std::vector<int32_t>> cell_ids(grids.size());
  for (size_t gi = 0; gi < grids.size(); ++gi) {
    const FaceGrid& g = grids[gi];
    cell_ids[gi].assign(g.cells.size(), -1);
    if (g.face >= 0) net.face_first[g.face] = net.size();
    for (size_t c = 0; c < g.cells.size(); ++c) {
      if (!g.inside[c]) continue;
      cell_ids[gi][c] = net.size();
      net.points.push_back(g.cells[c]);
      net.points.back().face = g.face;
    }
    if (g.face >= 0) net.face_count[g.face] = net.size() - net.face_first[g.face];
  }

  // Grid links (at most 8 per point, fixed-stride) and border flags.
  const int32_t n = net.size();
  std::vector<int32_t> grid_links(static_cast<size_t>(n) * 8, -1);
  std::vector<uint8_t> grid_count(n, 0);
  std::vector<uint8_t> border(n, 0);
  for (size_t gi = 0; gi < grids.size(); ++gi) {
    const FaceGrid& g = grids[gi];
    for (int32_t j = 0; j < g.nv; ++j) {
      for (int32_t i = 0; i < g.nu; ++i) {
        const int32_t id = cell_ids[gi][j * g.nu + i];
        if (id < 0) continue;
        for (int32_t dj = -1; dj <= 1; ++dj) {
          for (int32_t di = -1; di <= 1; ++di) {
            if (di == 0 && dj == 0) continue;
            const int32_t ii = i + di, jj = j + dj;
            const int32_t other = (ii < 0 || jj < 0 || ii >= g.nu || jj >= g.nv)
                                      ? -1
                                      : cell_ids[gi][jj * g.nu + ii];
            if (other < 0) {
              border[id] = 1;
            } else {
              grid_links[static_cast<size_t>(id) * 8 + grid_count[id]++] = other;
            }
          }
        }
      }
    }
  }
  auto is_grid_neighbour = [&](int32_t a, int32_t b) {
    const int32_t* l = &grid_links[static_cast<size_t>(a) * 8];
    return std::find(l, l + grid_count[a], b) != l + grid_count[a];
  };

  // Cross links between border points of adjacent faces (and across seams).
  std::vector<std::vector<int32_t>> neighbours_of_face(max_face + 1);
  for (const auto& [a, b] : adjacent_faces) {
    if (a < 0 || b < 0 || a > max_face || b > max_face || a == b) continue;
    neighbours_of_face[a].push_back(b);
    neighbours_of_face[b].push_back(a);
  }
  auto faces_adjacent = [&](int32_t a, int32_t b) {
    const auto& l = neighbours_of_face[a];
    return std::find(l.begin(), l.end(), b) != l.end();
  };
  std::vector<int32_t> border_ids;
  std::vector<Vec3> positions;
  for (int32_t i = 0; i < n; ++i)
    if (border[i]) border_ids.push_back(i);
  positions.reserve(n);
  for (const SamplePoint& p : net.points) positions.push_back(p.position);
  std::vector<std::pair<int32_t, int32_t>> cross;  // both directions
  if (!border_ids.empty() && link_radius > 0.0) {
    PointGrid index(positions, link_radius, border_ids);
    std::vector<int32_t> near;
    std::vector<std::pair<int32_t, std::pair<double, int32_t>>> best;
    for (int32_t p : border_ids) {
      const int32_t face = net.points[p].face;
      index.Within(positions[p], link_radius, &near);
      best.clear();  // nearest candidate per other face
      for (int32_t q : near) {
        if (q == p) continue;
        const int32_t qface = net.points[q].face;
        if (qface == face) {
          // Same face: only across a seam, i.e. not within two grid steps.
          if (is_grid_neighbour(p, q)) continue;
          bool second_ring = false;
          for (int32_t k = 0; k < grid_count[p] && !second_ring; ++k)
            second_ring = is_grid_neighbour(grid_links[static_cast<size_t>(p) * 8 + k], q);
          if (second_ring) continue;
        } else if (!faces_adjacent(face, qface)) {
          continue;
        }
        const double d2 = (positions[q] - positions[p]).squaredNorm();
        auto it = std::find_if(best.begin(), best.end(),
                               [&](const auto& b) { return b.first == qface; });
        if (it == best.end()) {
          best.push_back({qface, {d2, q}});
        } else if (std::make_pair(d2, q) < it->second) {
          it->second = {d2, q};
        }
      }
      for (const auto& b : best) {
        cross.push_back({p, b.second.second});
        cross.push_back({b.second.second, p});
      }
    }
  }
  std::sort(cross.begin(), cross.end());
  cross.erase(std::unique(cross.begin(), cross.end()), cross.end());

  // Compress: grid links first, then cross links, per point.
  net.link_offsets.resize(n + 1);
  net.grid_link_count.assign(grid_count.begin(), grid_count.end());
  net.links.reserve(static_cast<size_t>(n) * 8 + cross.size());
  net.link_offsets[0] = 0;
  size_t c = 0;
  for (int32_t i = 0; i < n; ++i) {
    const int32_t* l = &grid_links[static_cast<size_t>(i) * 8];
    net.links.insert(net.links.end(), l, l + grid_count[i]);
    for (; c < cross.size() && cross[c].first == i; ++c) net.links.push_back(cross[c].second);
    net.link_offsets[i + 1] = static_cast<int32_t>(net.links.size());
  }
  return net;
}

std::vector<int32_t> ChoosePairingSubset(const SampleNet& net, int32_t count,
                                         uint64_t seed) {
  std::vector<int32_t> eligible;
  for (int32_t i = 0; i < net.size(); ++i)
    if (!net.points[i].umbilic) eligible.push_back(i);
  if (count >= static_cast<int32_t>(eligible.size())) return eligible;
  if (count <= 0) return {};
  // Partial Fisher-Yates with our own index draw: std::shuffle and
  // std::uniform_int_distribution are not specified bit-for-bit across
  // standard libraries, and the same seed must give the same subset.
  std::mt19937_64 rng(seed);
  for (int32_t i = 0; i < count; ++i) {
    const uint64_t span = eligible.size() - i;
    const int32_t j = i + static_cast<int32_t>(rng() % span);
    std::swap(eligible[i], eligible[j]);
  }
  eligible.resize(count);
  std::sort(eligible.begin(), eligible.end());
  return eligible;
}

}  // namespace isodex
