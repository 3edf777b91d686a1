#include "core/face_seeds.h"

#include <algorithm>

namespace isodex {

std::vector<Vote> SeedsOnUnmatchedFaces(const SampleNet& a, const std::vector<bool>& matched,
                                        const PointGrid& b_grid, const RigidTransform& t,
                                        double radius, int32_t per_face) {
  std::vector<Vote> seeds;
  for (size_t f = 0; f < a.face_count.size(); ++f) {
    const int32_t n = a.face_count[f], first = a.face_first[f];
    int32_t in_face = 0;
    for (int32_t k = 0; k < n; ++k) in_face += matched[first + k];
    if (n == 0 || 2 * in_face >= n) continue;
    int32_t tried = 0;
    for (int32_t k = 0; k < n && tried < per_face; k += std::max(1, n / 3)) {
      const int32_t i = first + k;
      if (matched[i]) continue;
      ++tried;
      const int32_t j = b_grid.Nearest(t.Apply(a.points[i].position), radius);
      if (j < 0) continue;
      Vote v;
      v.a = i;
      v.b = j;
      v.transform = t;
      seeds.push_back(v);
    }
  }
  return seeds;
}

}  // namespace isodex
