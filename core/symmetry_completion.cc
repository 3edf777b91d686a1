#include "core/symmetry_completion.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <memory>
#include <numeric>
#include <optional>

#include "core/face_seeds.h"
#include "core/point_grid.h"

namespace isodex {
namespace {

bool CanBeWholePart(IsometryClass c) {
  return c == IsometryClass::kReflection || c == IsometryClass::kRotation ||
         c == IsometryClass::kRotoreflection;
}

// The seeds of one completion: spread correspondences, then points of the
// faces left mostly unmatched paired with their images' nearest points
// (other than themselves).
std::vector<Vote> CompletionSeeds(const SampleNet& net, const PointGrid& grid,
                                  const RigidTransform& t, const PatchCorrespondence& c,
                                  double radius, const CompletionOptions& options) {
  std::vector<Vote> seeds;
  const size_t m = c.a.size();
  const size_t step = std::max<size_t>(1, m / std::max(1, options.kept_seeds));
  for (size_t k = 0; k < m; k += step) {
    Vote v;
    v.a = c.a[k];
    v.b = c.b[k];
    v.transform = t;
    seeds.push_back(v);
  }
  std::vector<bool> matched(net.size(), false);
  for (const std::vector<int32_t>* side : {&c.a, &c.b})
    for (int32_t i : *side) matched[i] = true;
  for (const Vote& v :
       SeedsOnUnmatchedFaces(net, matched, grid, t, radius, options.seeds_per_face))
    if (v.b != v.a) seeds.push_back(v);
  return seeds;
}

// Whether t is an involution (t o t = identity): reflections, half-turns
// and the inversion.
bool IsInvolution(const Symmetry& s) {
  const IsometryClass c = s.params.cls;
  if (c == IsometryClass::kReflection) return true;
  if (c != IsometryClass::kRotation && c != IsometryClass::kRotoreflection) return false;
  return std::abs(s.params.angle - M_PI) < 1e-3;
}

// The correspondences of an involution made symmetric: (p, q) and (q, p)
// for every pair (T(p) near q implies T(q) near p). Its two patches are
// then the same point set.
PatchCorrespondence Symmetrised(const PatchCorrespondence& c) {
  std::set<std::pair<int32_t, int32_t>> seen;
  PatchCorrespondence out;
  auto add = [&](int32_t a, int32_t b, double d) {
    if (!seen.insert({a, b}).second) return;
    out.a.push_back(a);
    out.b.push_back(b);
    out.deviation.push_back(d);
  };
  for (size_t k = 0; k < c.a.size(); ++k) {
    const double d = k < c.deviation.size() ? c.deviation[k] : 0.0;
    add(c.a[k], c.b[k], d);
    add(c.b[k], c.a[k], d);
  }
  return out;
}

// Orders the symmetries by coverage (largest first; ties: more support
// first), moving their correspondences along and renumbering
// cluster_symmetry.
void Reorder(ValidationResult* result) {
  const size_t n = result->symmetries.size();
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int32_t x, int32_t y) {
    const Symmetry& a = result->symmetries[x];
    const Symmetry& b = result->symmetries[y];
    if (a.coverage != b.coverage) return a.coverage > b.coverage;
    return a.support > b.support;
  });
  std::vector<int32_t> new_id(n);
  std::vector<Symmetry> symmetries(n);
  std::vector<PatchCorrespondence> correspondences(n);
  for (size_t k = 0; k < n; ++k) {
    new_id[order[k]] = static_cast<int32_t>(k);
    symmetries[k] = std::move(result->symmetries[order[k]]);
    symmetries[k].id = static_cast<int32_t>(k);
    if (order[k] < static_cast<int32_t>(result->correspondences.size()))
      correspondences[k] = std::move(result->correspondences[order[k]]);
  }
  result->symmetries = std::move(symmetries);
  result->correspondences = std::move(correspondences);
  for (int32_t& s : result->cluster_symmetry)
    if (s >= 0 && s < static_cast<int32_t>(n)) s = new_id[s];
}

}  // namespace

int32_t CompleteSymmetries(const SampleNet& net, const Vec3& reference, const Box3& box,
                           const ValidationOptions& validation, ValidationResult* result,
                           const CompletionOptions& options) {
  const double model_area = NetArea(net);
  if (net.size() == 0 || model_area <= 0 || net.face_first.size() != net.face_count.size())
    return 0;
  std::vector<Vec3> pos(net.size());
  for (int32_t i = 0; i < net.size(); ++i) pos[i] = net.points[i].position;
  const double h = net.spacing;
  const double radius = validation.seed_radius * h;
  std::unique_ptr<PointGrid> grid;
  int32_t tried = 0, grown = 0;
  // Symmetries are ordered by coverage: the first candidates are the largest.
  for (size_t s = 0; s < result->symmetries.size() && tried < options.max_symmetries; ++s) {
    Symmetry& sym = result->symmetries[s];
    if (!CanBeWholePart(sym.params.cls)) continue;
    if (sym.coverage < options.min_coverage) continue;
    if (s >= result->correspondences.size()) continue;
    ++tried;
    if (sym.coverage < options.max_coverage) {
      if (!grid) grid = std::make_unique<PointGrid>(pos, std::max(radius, h));
      const std::vector<Vote> seeds =
          CompletionSeeds(net, *grid, sym.transform, result->correspondences[s], radius, options);
      ValidationOptions vo = validation;
      vo.max_seeds = std::max<int32_t>(vo.max_seeds, static_cast<int32_t>(seeds.size()));
      std::optional<GrownPatchPair> again = GrowPatchPair(
          net, net, sym.transform, sym.params.cls, seeds, reference, box.Diagonal(), vo);
      if (again && again->params.cls == sym.params.cls) {
        Symmetry grown_sym = SymmetryFromPatchPair(net, net, *again, model_area);
        if (grown_sym.coverage > sym.coverage + 1e-3) {
          grown_sym.id = sym.id;
          grown_sym.support = sym.support;
          sym = std::move(grown_sym);
          result->correspondences[s] = std::move(again->matches);
          ++grown;
        }
      }
    }
    // An involution's patches, one grown from each side, are made one.
    if (IsInvolution(sym)) {
      GrownPatchPair pair;
      pair.transform = sym.transform;
      pair.params = sym.params;
      pair.matches = Symmetrised(result->correspondences[s]);
      pair.rms = sym.rms_deviation;
      pair.support = sym.support;
      Symmetry both = SymmetryFromPatchPair(net, net, pair, model_area);
      both.id = sym.id;
      sym = std::move(both);
      result->correspondences[s] = std::move(pair.matches);
    }
  }
  if (grown > 0) Reorder(result);
  return grown;
}

}  // namespace isodex
