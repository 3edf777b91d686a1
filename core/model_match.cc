#include "core/model_match.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <set>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "core/face_seeds.h"
#include "core/growth.h"
#include "core/pairing.h"
#include "core/part_alignment.h"
#include "core/point_grid.h"

namespace isodex {
namespace {

Box3 BoxOf(const SampleNet& net) {
  Box3 b;
  for (const SamplePoint& p : net.points) b.Add(p.position);
  return b;
}

double AreaOf(const SampleNet& net, const std::vector<int32_t>& ids) {
  double a = 0.0;
  for (int32_t i : ids) a += net.points[i].area;
  return a;
}

std::vector<int32_t> Distinct(std::vector<int32_t> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

// The fixed motion the query is moved by before pairing: the pipeline
// drops identity votes and never validates an isometry near the identity
// (within one model those are not symmetries), but between two models the
// same pose is the best match. Moving Q far off by a generic motion S and
// composing back, T = T' o S, keeps every machinery as it is.
RigidTransform QueryShift(double diagonal) {
  RigidTransform s;
  s.rotation = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  s.translation = 3.0 * diagonal * Vec3(0.6, -0.3, 0.74);
  return s;
}

SampleNet Moved(const SampleNet& net, const RigidTransform& s) {
  SampleNet out = net;
  for (SamplePoint& p : out.points) {
    p.position = s.Apply(p.position);
    p.normal = s.ApplyLinear(p.normal);
    p.t1 = s.ApplyLinear(p.t1);
    p.t2 = s.ApplyLinear(p.t2);
  }
  return out;
}

// Connected groups of the face correspondence graph: (query face,
// candidate face) pairs carried by at least max(2, 10% of the query face's
// matched points) correspondences.
std::vector<FacePatchMatch> FaceGroups(const SampleNet& q, const SampleNet& c,
                                       const PatchCorrespondence& m) {
  std::map<std::pair<int32_t, int32_t>, int32_t> pair_count;
  std::map<int32_t, int32_t> q_count;
  for (size_t k = 0; k < m.a.size(); ++k) {
    const int32_t fq = q.points[m.a[k]].face, fc = c.points[m.b[k]].face;
    pair_count[{fq, fc}]++;
    q_count[fq]++;
  }
  // Union-find over nodes: query faces as (0, f), candidate faces as (1, f).
  std::map<std::pair<int, int32_t>, std::pair<int, int32_t>> parent;
  auto find = [&](std::pair<int, int32_t> x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& [fp, n] : pair_count) {
    if (n < std::max(2, q_count[fp.first] / 10)) continue;
    const std::pair<int, int32_t> u{0, fp.first}, v{1, fp.second};
    if (!parent.count(u)) parent[u] = u;
    if (!parent.count(v)) parent[v] = v;
    parent[find(u)] = find(v);
  }
  std::map<std::pair<int, int32_t>, FacePatchMatch> groups;
  for (auto& [node, unused] : parent) {
    FacePatchMatch& g = groups[find(node)];
    (node.first == 0 ? g.query_faces : g.candidate_faces).push_back(node.second);
  }
  std::vector<FacePatchMatch> out;
  for (auto& [root, g] : groups) {
    std::sort(g.query_faces.begin(), g.query_faces.end());
    std::sort(g.candidate_faces.begin(), g.candidate_faces.end());
    out.push_back(std::move(g));
  }
  std::sort(out.begin(), out.end(), [](const FacePatchMatch& x, const FacePatchMatch& y) {
    return x.query_faces < y.query_faces;
  });
  return out;
}



// Directed links (i, j) of NetFromPoints, found from i: the up to 8
// nearest points of i's face within grid_r, and the nearest point of every
// other face within cross_r.
void LinksFromPoints(const SampleNet& net, const std::vector<Vec3>& pos,
                     double grid_r, double cross_r,
                     std::vector<std::pair<int32_t, int32_t>>* grid_edges,
                     std::vector<std::pair<int32_t, int32_t>>* cross_edges) {
  const int32_t n = net.size();
  PointGrid index(pos, grid_r);
  std::vector<int32_t> near;
  std::vector<std::pair<double, int32_t>> same;
  std::vector<std::pair<int32_t, std::pair<double, int32_t>>> other;  // face, (d, j)
  for (int32_t i = 0; i < n; ++i) {
    near.clear();
    index.Within(pos[i], grid_r, &near);
    same.clear();
    other.clear();
    const int32_t fi = net.points[i].face;
    for (int32_t j : near) {
      if (j == i) continue;
      const double d = (pos[j] - pos[i]).squaredNorm();
      const int32_t fj = net.points[j].face;
      if (fj == fi) {
        same.push_back({d, j});
      } else if (d <= cross_r * cross_r) {
        other.push_back({fj, {d, j}});
      }
    }
    if (same.size() > 8) {
      std::nth_element(same.begin(), same.begin() + 8, same.end());
      same.resize(8);
    }
    for (const auto& dj : same) {
      grid_edges->push_back({i, dj.second});
      grid_edges->push_back({dj.second, i});
    }
    std::sort(other.begin(), other.end());
    for (size_t k = 0; k < other.size(); ++k) {
      if (k > 0 && other[k].first == other[k - 1].first) continue;  // nearest per face
      cross_edges->push_back({i, other[k].second.second});
      cross_edges->push_back({other[k].second.second, i});
    }
  }
}

// The net's link arrays from the sorted, distinct edges: per point its grid
// links, then its cross links.
void StoreLinks(const std::vector<std::pair<int32_t, int32_t>>& grid_edges,
                const std::vector<std::pair<int32_t, int32_t>>& cross_edges,
                SampleNet* net) {
  const int32_t n = net->size();
  net->link_offsets.assign(n + 1, 0);
  net->grid_link_count.assign(n, 0);
  net->links.reserve(grid_edges.size() + cross_edges.size());
  size_t g = 0, c = 0;
  for (int32_t i = 0; i < n; ++i) {
    const size_t g0 = g;
    while (g < grid_edges.size() && grid_edges[g].first == i) net->links.push_back(grid_edges[g++].second);
    net->grid_link_count[i] = static_cast<uint8_t>(std::min<size_t>(g - g0, 255));
    while (c < cross_edges.size() && cross_edges[c].first == i) net->links.push_back(cross_edges[c++].second);
    net->link_offsets[i + 1] = static_cast<int32_t>(net->links.size());
  }
}

// face_first / face_count of the points grouped by face.
void StoreFaceRanges(SampleNet* net) {
  const int32_t n = net->size();
  int32_t max_face = -1;
  for (const SamplePoint& p : net->points) max_face = std::max(max_face, p.face);
  net->face_first.assign(max_face + 1, 0);
  net->face_count.assign(max_face + 1, 0);
  for (int32_t i = n - 1; i >= 0; --i) {
    const int32_t f = net->points[i].face;
    if (f < 0) continue;
    net->face_first[f] = i;
    net->face_count[f]++;
  }
}

// The votes Q -> C: pairs of Q's pairing points with C's non-umbilic points.
std::vector<Vote> VotesBetween(const SampleNet& qs, const SampleNet& c,
                               const ModelInfo& c_info, double diag,
                               const ModelMatchOptions& options) {
  std::vector<int32_t> c_ids;
  for (int32_t i = 0; i < c.size(); ++i)
    if (!c.points[i].umbilic) c_ids.push_back(i);
  VoteOptions vopt = options.votes;
  vopt.pairing.max_partners_per_point = options.max_partners;
  const std::vector<PointPair> pairs = PairPointsBetween(qs, qs.pairing, c, c_ids, vopt.pairing);
  std::vector<Vote> votes = VotesFromPairs(qs, c, pairs, c_info.centroid, diag, vopt);
  AddFlippedVotes(qs, qs.pairing, c, c_ids, /*same_net=*/false, c_info.centroid, diag, vopt,
                  &votes);
  return votes;
}

// Consensus over the images of four anchors spanning the moved query:
// two votes agree when they move every anchor alike.
struct Consensus {
  std::vector<std::array<Vec3, 4>> image;  // per vote
  std::vector<bool> indirect;              // per vote
  double tau = 0.0;                        // agreement distance

  // Every anchor's images by votes i and j within `limit` of each other
  // (stops at the first that is not).
  bool GapWithin(int32_t i, int32_t j, double limit) const {
    for (int k = 0; k < 4; ++k)
      if ((image[i][k] - image[j][k]).norm() > limit) return false;
    return true;
  }
  bool Agree(int32_t i, int32_t j) const {
    return indirect[j] == indirect[i] && GapWithin(i, j, tau);
  }
};

Consensus ConsensusOf(const SampleNet& qs, const std::vector<Vote>& votes,
                      double diag_q, const ModelMatchOptions& options) {
  Vec3 centre = Vec3::Zero();
  for (const SamplePoint& p : qs.points) centre += p.position;
  centre /= static_cast<double>(qs.size());
  const std::array<Vec3, 4> anchors = {centre, centre + 0.5 * diag_q * Vec3::UnitX(),
                                       centre + 0.5 * diag_q * Vec3::UnitY(),
                                       centre + 0.5 * diag_q * Vec3::UnitZ()};
  const int32_t nv = static_cast<int32_t>(votes.size());
  Consensus con;
  con.image.resize(nv);
  con.indirect.resize(nv);
  for (int32_t i = 0; i < nv; ++i) {
    for (int k = 0; k < 4; ++k) con.image[i][k] = votes[i].transform.Apply(anchors[k]);
    con.indirect[i] = votes[i].transform.rotation.determinant() < 0;
  }
  con.tau = options.agree_fraction * diag_q;
  return con;
}

// The hypotheses to validate: of `hypotheses` evenly spread (seeded) votes,
// those most agreed with, at least min_votes, at most max_transforms, of an
// admitted handedness, none within 2 tau of one chosen before.
std::vector<int32_t> ChosenHypotheses(const Consensus& con,
                                      const ModelMatchOptions& options) {
  const int32_t nv = static_cast<int32_t>(con.image.size());
  const int32_t h = std::min(nv, std::max(1, options.hypotheses));
  // Votes that agree have their first anchor's images within tau, so only
  // the votes a grid of the first images finds within (a hair more than)
  // tau are tested: the same counts as testing every vote.
  std::vector<Vec3> first(static_cast<size_t>(nv));
  bool finite = true;
  for (int32_t j = 0; j < nv; ++j) {
    first[j] = con.image[j][0];
    finite = finite && first[j].allFinite();
  }
  const bool gridded = finite && con.tau > 0 && std::isfinite(con.tau);
  std::optional<PointGrid> grid;
  if (gridded) grid.emplace(first, con.tau);
  std::vector<int32_t> near;
  std::vector<std::pair<int32_t, int32_t>> scored;  // (-count, vote)
  for (int32_t s = 0; s < h; ++s) {
    const int32_t i = static_cast<int32_t>((static_cast<int64_t>(s) * nv) / h +
                                           (options.seed % std::max(1, nv / h)));
    const int32_t vi = std::min(i, nv - 1);
    int32_t count = 0;
    if (gridded) {
      grid->Within(first[vi], con.tau * (1.0 + 1e-9), &near);
      for (int32_t j : near)
        if (con.Agree(vi, j)) ++count;
    } else {
      for (int32_t j = 0; j < nv; ++j)
        if (con.Agree(vi, j)) ++count;
    }
    scored.push_back({-count, vi});
  }
  std::sort(scored.begin(), scored.end());
  std::vector<int32_t> chosen;
  int32_t taken[2] = {0, 0};  // slots used by direct / indirect transforms
  for (const auto& [neg, vi] : scored) {
    if (-neg < options.min_votes) break;
    // Only transforms of an admitted handedness take a slot, and each
    // handedness has its own: the mirror images of a symmetric part must
    // not crowd out the direct motion that decides it is no chiral pair.
    if (!(con.indirect[vi] ? options.indirect : options.direct)) continue;
    if (taken[con.indirect[vi] ? 1 : 0] >= options.max_transforms) continue;
    bool dup = false;
    for (int32_t cv : chosen)
      if (con.indirect[cv] == con.indirect[vi] && con.GapWithin(cv, vi, 2 * con.tau)) dup = true;
    if (!dup) {
      chosen.push_back(vi);
      ++taken[con.indirect[vi] ? 1 : 0];
    }
  }
  return chosen;
}

// One validated transform before merging.
struct Found {
  RigidTransform t;  // qs -> c
  PatchCorrespondence fwd;
  std::vector<int32_t> c_points;
  double rms;
  int32_t votes;
};

// What the validation of each hypothesis reads: the nets (Q moved), their
// infos and sizes, and C's point grid, built when first needed.
struct MatchNets {
  const SampleNet& q;
  const SampleNet& qs;  // q moved by the query shift
  const SampleNet& c;
  const ModelInfo& q_info;
  const ModelInfo& c_info;
  const ModelMatchOptions& options;
  double diag;
  double q_total;  // area of Q's net
  Box3 q_box;
  std::vector<Vec3> c_pos;
  std::unique_ptr<PointGrid> c_grid;
  std::unique_ptr<SurfaceTest> c_test;  // Q moved onto C (EstimatedCoverage)
  int32_t grown = 0, pruned = 0;        // ModelMatchResult's

  const PointGrid& CGrid(double h) {
    if (!c_grid) c_grid = std::make_unique<PointGrid>(c_pos, 2.0 * h);
    return *c_grid;
  }
  SurfaceTest& CTest() {
    if (!c_test) c_test = std::make_unique<SurfaceTest>(qs, c, options.validation);
    return *c_test;
  }

  double MatchedArea(const GrownPatchPair& fwd) const {
    return AreaOf(q, Distinct(fwd.matches.a));
  }
  // Whether a transform mapping `area` of Q settles its handedness
  // (ModelMatchOptions::handedness_margin).
  bool Settles(double area) const {
    return q_total > 0 &&
           area >= std::max(options.full_coverage, 1.0 - options.handedness_margin) * q_total;
  }
};

// A seed of transform t: Q's point i paired with the nearest point of C to
// its image, when one lies within the seed radius.
std::optional<Vote> SeedAt(const MatchNets& nets, const PointGrid& c_grid, const RigidTransform& t,
                           int32_t i, double h) {
  const int32_t j = c_grid.Nearest(t.Apply(nets.qs.points[i].position),
                                   nets.options.validation.seed_radius * h);
  if (j < 0) return std::nullopt;
  Vote v;
  v.a = i;
  v.b = j;
  v.transform = t;
  return v;
}

// The growth again after refining the transform over all of Q, seeded also
// on every face of Q left mostly unmatched (up to 3 points each, paired with
// their images' nearest points of C); nullopt when it grows no larger.
std::optional<GrownPatchPair> RegrownOverAll(MatchNets& nets,
                                             const GrownPatchPair& fwd,
                                             const std::vector<Vote>& members,
                                             IsometryClass cls) {
  const SampleNet& qs = nets.qs;
  const double h = std::max(qs.spacing, nets.c.spacing);
  const PointGrid& c_grid = nets.CGrid(h);
  const RigidTransform refined = RefineByIcp(qs, nets.c, c_grid, fwd.transform, h);
  std::vector<bool> is_matched(qs.size(), false);
  for (int32_t a : fwd.matches.a) is_matched[a] = true;
  std::vector<Vote> reseeded;
  for (const Vote& v : members) {
    Vote w = v;
    w.transform = refined;
    reseeded.push_back(w);
  }
  const std::vector<Vote> added_seeds = SeedsOnUnmatchedFaces(
      qs, is_matched, c_grid, refined, nets.options.validation.seed_radius * h, 3);
  reseeded.insert(reseeded.end(), added_seeds.begin(), added_seeds.end());
  const int32_t added = static_cast<int32_t>(added_seeds.size());
  ValidationOptions vo = nets.options.validation;
  vo.max_seeds += added;
  std::optional<GrownPatchPair> again =
      GrowPatchPair(qs, nets.c, refined, cls, reseeded, nets.c_info.centroid, nets.diag, vo);
  if (again && again->matches.a.size() > fwd.matches.a.size()) return again;
  return std::nullopt;
}

// C's matched points: grown back from C onto Q with the inverse, seeded by
// (up to ~300 of) the correspondences; C's side of them when that fails.
std::vector<int32_t> CandidatePoints(const MatchNets& nets, const GrownPatchPair& fwd,
                                     IsometryClass cls) {
  // Back growth only measures C's side: one round, few refinements.
  ValidationOptions back_options = nets.options.validation;
  back_options.growth_rounds = 1;
  back_options.refine_iterations = 2;
  const RigidTransform inv = fwd.transform.Inverse();
  std::vector<Vote> back;
  const size_t m = fwd.matches.a.size();
  const size_t step = std::max<size_t>(1, m / 300);
  for (size_t k = 0; k < m; k += step) {
    Vote v;
    v.a = fwd.matches.b[k];
    v.b = fwd.matches.a[k];
    v.transform = inv;
    back.push_back(v);
  }
  std::optional<GrownPatchPair> rev =
      GrowPatchPair(nets.c, nets.qs, inv, cls, back, nets.q_info.centroid, nets.diag,
                    back_options);
  std::vector<int32_t> points = rev ? Distinct(rev->matches.a) : Distinct(fwd.matches.b);
  // The growth stops at the first point the test rejects, and a rejected
  // point stays rejected, so on a face it reached it can leave a band of
  // points that the inverse does put on Q's surface: each point of those
  // faces is tested once more on its own.
  const SampleNet& c = nets.c;
  std::vector<uint8_t> in(static_cast<size_t>(c.size()), 0);
  std::vector<uint8_t> reached(c.face_count.size(), 0);
  for (int32_t i : points) {
    in[i] = 1;
    const int32_t f = c.points[i].face;
    if (f >= 0 && f < static_cast<int32_t>(reached.size())) reached[f] = 1;
  }
  SurfaceTest test(c, nets.qs, back_options);
  for (int32_t i = 0; i < c.size(); ++i) {
    const int32_t f = c.points[i].face;
    if (in[i] || f < 0 || f >= static_cast<int32_t>(reached.size()) || !reached[f]) continue;
    if (test.Test(inv, i).b >= 0) points.push_back(i);
  }
  std::sort(points.begin(), points.end());
  return points;
}

// Adds f to `found`, merged into the first transform it agrees with (the
// larger patch's transform and RMS kept).
void AddOrMerge(Found f, const Box3& c_box, double tolerance,
                std::vector<Found>* found) {
  for (Found& g : *found) {
    if (TransformDiscrepancy(g.t, f.t, c_box) <= tolerance) {
      if (f.fwd.a.size() > g.fwd.a.size()) std::swap(g.t, f.t), std::swap(g.rms, f.rms);
      g.fwd.a.insert(g.fwd.a.end(), f.fwd.a.begin(), f.fwd.a.end());
      g.fwd.b.insert(g.fwd.b.end(), f.fwd.b.begin(), f.fwd.b.end());
      g.fwd.deviation.insert(g.fwd.deviation.end(), f.fwd.deviation.begin(),
                             f.fwd.deviation.end());
      g.c_points = Distinct([&] {
        std::vector<int32_t> u = g.c_points;
        u.insert(u.end(), f.c_points.begin(), f.c_points.end());
        return u;
      }());
      g.votes += f.votes;
      return;
    }
  }
  found->push_back(std::move(f));
}

// The most of Q's area a found transform of each handedness maps.
std::array<double, 2> BestAreas(const MatchNets& nets, const std::vector<Found>& found) {
  std::array<double, 2> best = {0.0, 0.0};
  for (const Found& f : found) {
    const int hand = f.t.rotation.determinant() < 0 ? 1 : 0;
    best[hand] = std::max(best[hand], AreaOf(nets.q, Distinct(f.fwd.a)));
  }
  return best;
}

// The share of Q's area, on about estimate_points points spread over its
// net, that passes the growth's surface test under t
// (ModelMatchOptions::prune_slack).
double EstimatedCoverage(MatchNets& nets, const RigidTransform& t) {
  const SampleNet& qs = nets.qs;
  SurfaceTest& test = nets.CTest();
  const int32_t step = std::max<int32_t>(1, qs.size() / std::max(1, nets.options.estimate_points));
  double tried = 0.0, passed = 0.0;
  for (int32_t i = 0; i < qs.size(); i += step) {
    const double a = qs.points[i].area;
    tried += a;
    if (test.Test(t, i).b >= 0) passed += a;
  }
  return tried > 0 ? passed / tried : 0.0;
}

// What a transform of `hand` must map of Q to change the answer (a
// share), given each hand's best mapped area `best`: a direct match
// matters within the margin below the best indirect one (it makes that one
// no chiral pair), an indirect one only beyond it above the best direct
// one.
double MustBeat(const MatchNets& nets, int hand, const std::array<double, 2>& best) {
  if (!(nets.q_total > 0)) return 0.0;
  const double own = best[hand] / nets.q_total, other = best[1 - hand] / nets.q_total;
  const double margin = nets.options.handedness_margin;
  return hand == 0 ? std::max(own, other - margin) : std::max(own, other + margin);
}

// Whether any transform of `hand` could change the answer: none maps
// more than all of Q, so none can when it must beat all of it (an
// indirect transform once a direct one maps more than 1 - margin of Q).
// Always with prune_slack 0.
bool HandMatters(const MatchNets& nets, int hand, const std::array<double, 2>& best) {
  return !(nets.options.prune_slack > 0) || MustBeat(nets, hand, best) < 1.0;
}

// Whether it is worth estimating a transform of `hand` (an estimate of at
// most 1 could fall short by the slack).
bool MayPrune(const MatchNets& nets, int hand, const std::array<double, 2>& best) {
  const double slack = nets.options.prune_slack;
  return slack > 0 && MustBeat(nets, hand, best) > slack;
}

// Whether transform t (qs -> c) cannot change the answer
// (ModelMatchOptions::prune_slack).
// `slack` is prune_slack, or composed_prune_slack for a composed self-map.
bool CannotMatter(MatchNets& nets, const RigidTransform& t, const std::array<double, 2>& best,
                  double slack) {
  const int hand = t.rotation.determinant() < 0 ? 1 : 0;
  if (!MayPrune(nets, hand, best)) return false;
  const double must_beat = MustBeat(nets, hand, best);
  const bool pruned = EstimatedCoverage(nets, t) + slack < must_beat;
  nets.pruned += pruned;
  return pruned;
}

// Validates each chosen hypothesis (Q onto C, then C back onto Q) and
// merges the transforms that agree.
std::vector<Found> ValidatedTransforms(MatchNets& nets, const std::vector<Vote>& votes,
                                       const Consensus& con,
                                       const std::vector<int32_t>& chosen) {
  const ModelMatchOptions& options = nets.options;
  const int32_t nv = static_cast<int32_t>(votes.size());
  const Box3 c_box = BoxOf(nets.c);
  std::vector<Found> found;
  bool done[2] = {false, false};  // a direct / indirect match settling its hand
  bool regrown[2] = {false, false};  // a direct / indirect growth redone
  for (int32_t vi : chosen) {
    const int hand = con.indirect[vi] ? 1 : 0;
    if (done[hand]) continue;
    if (!(con.indirect[vi] ? options.indirect : options.direct)) continue;
    // A direct match settling its hand ends the search; an indirect one
    // does not: a direct one may match as well (the part has a mirror
    // plane, so its mirror image is a moved copy and the pair is not
    // chiral).
    if (options.stop_at_full && done[0]) break;
    if (options.prune_slack > 0 && !found.empty()) {
      const std::array<double, 2> best = BestAreas(nets, found);
      if (!HandMatters(nets, hand, best)) continue;
      // A vote is a few degrees off: it is estimated after the ICP that
      // RegrownOverAll would refine it by (and grown as it is).
      if (MayPrune(nets, hand, best)) {
        const double h = std::max(nets.qs.spacing, nets.c.spacing);
        const RigidTransform refined =
            RefineByIcp(nets.qs, nets.c, nets.CGrid(h), votes[vi].transform, h);
        if (CannotMatter(nets, refined, best, options.prune_slack)) continue;
      }
    }
    std::vector<Vote> members;
    for (int32_t j = 0; j < nv; ++j)
      if (con.Agree(vi, j)) members.push_back(votes[j]);
    const IsometryClass cls = con.indirect[vi] ? IsometryClass::kRotoreflection : IsometryClass::kScrew;
    ++nets.grown;
    std::optional<GrownPatchPair> fwd =
        GrowPatchPair(nets.qs, nets.c, votes[vi].transform, cls, members, nets.c_info.centroid,
                      nets.diag, options.validation);
    if (!fwd) continue;
    // The growth stops where Q's image leaves C's surface by more than the
    // test's tolerance, and a rejected point stays rejected. A patch whose
    // surfaces leave a direction free (cylinders and planes parallel to
    // one axis: the sides and holes of a block) pins the transform only
    // across it, so a vote off along that direction by more than the
    // tolerance grows the sides alone and the refinement cannot recover the
    // rest; and the growth reaches only the connected regions of Q's net
    // that hold a seed (a part of several bodies keeps regions no seed vote
    // fell on). So when the growth covers less than full_coverage of Q:
    // refine the transform over all of Q (point-to-plane ICP against C's
    // nearest points, the fit the patch alone could not make), seed every
    // face left mostly unmatched, grow again, and keep the larger patch.
    // Only for the best-supported validated transform of each handedness
    // (a part with many partial self-matches would otherwise pay a second
    // growth for each).
    if (!regrown[hand] && nets.q_total > 0 &&
        nets.MatchedArea(*fwd) < options.full_coverage * nets.q_total) {
      regrown[hand] = true;
      std::optional<GrownPatchPair> again = RegrownOverAll(nets, *fwd, members, cls);
      if (again) fwd = std::move(again);
    }
    std::vector<int32_t> c_points = CandidatePoints(nets, *fwd, cls);
    // Settled at 0.95 rather than 0.99, the mirrored copy of an SC-82AB
    // came back direct: its best-supported indirect hypothesis was the
    // mirror image composed with the part's 0.973 near-symmetry, and its
    // exact mirror image was never validated.
    if (nets.Settles(nets.MatchedArea(*fwd))) done[hand] = true;
    Found f{fwd->transform, fwd->matches, std::move(c_points), fwd->rms,
            static_cast<int32_t>(members.size())};
    AddOrMerge(std::move(f), c_box, options.validation.merge_tolerance * nets.diag, &found);
  }
  return found;
}

// Validates the whole-part alignments (core/part_alignment.h) of each
// admitted handedness that no validated transform already covers: seeds
// are points of Q spread over its net paired with their images' nearest
// points of C; a partial growth is refined over all of Q as for votes.
// Validates transform t (qs -> c) seeded from alignment_seeds points of Q
// paired with their images' nearest points of C, refined over all of Q when
// the growth covers less than full_coverage; adds it to `found`. The area
// of Q it maps; 0 when it does not grow.
double ValidateSeeded(MatchNets& nets, const RigidTransform& t, std::vector<Found>* found) {
  const ModelMatchOptions& options = nets.options;
  const SampleNet& qs = nets.qs;
  const double h = std::max(qs.spacing, nets.c.spacing);
  const PointGrid& c_grid = nets.CGrid(h);
  const int hand = t.rotation.determinant() < 0 ? 1 : 0;
  std::vector<Vote> seeds;
  const int32_t step = std::max<int32_t>(1, qs.size() / options.alignment_seeds);
  for (int32_t i = 0; i < qs.size(); i += step) {
    if (std::optional<Vote> v = SeedAt(nets, c_grid, t, i, h)) seeds.push_back(*v);
  }
  if (static_cast<int32_t>(seeds.size()) < options.min_votes) return 0.0;
  const IsometryClass cls = hand ? IsometryClass::kRotoreflection : IsometryClass::kScrew;
  ValidationOptions vo = options.validation;
  vo.max_seeds = std::max<int32_t>(vo.max_seeds, static_cast<int32_t>(seeds.size()));
  ++nets.grown;
  std::optional<GrownPatchPair> fwd =
      GrowPatchPair(qs, nets.c, t, cls, seeds, nets.c_info.centroid, nets.diag, vo);
  if (!fwd) return 0.0;
  if (nets.q_total > 0 && nets.MatchedArea(*fwd) < options.full_coverage * nets.q_total) {
    std::optional<GrownPatchPair> again = RegrownOverAll(nets, *fwd, seeds, cls);
    if (again) fwd = std::move(again);
  }
  const double area = nets.MatchedArea(*fwd);
  std::vector<int32_t> c_points = CandidatePoints(nets, *fwd, cls);
  Found f{fwd->transform, fwd->matches, std::move(c_points), fwd->rms,
          static_cast<int32_t>(seeds.size())};
  AddOrMerge(std::move(f), BoxOf(nets.c), options.validation.merge_tolerance * nets.diag,
             found);
  return area;
}

// For each admitted handedness that no transform settles: the found
// transforms that map full_coverage of Q, composed with Q's self-maps
// (ModelMatchOptions::query_symmetries) into that handedness, validated
// unless a found transform is one already. `shift` moved q to qs.
void ValidateComposed(MatchNets& nets, const RigidTransform& shift, std::vector<Found>* found) {
  const ModelMatchOptions& options = nets.options;
  if (options.query_symmetries.empty() || nets.q_total <= 0) return;
  std::array<double, 2> best = {0.0, 0.0};
  std::vector<RigidTransform> bases;
  for (const Found& f : *found) {
    const double area = AreaOf(nets.q, Distinct(f.fwd.a));
    double& hand_best = best[f.t.rotation.determinant() < 0 ? 1 : 0];
    hand_best = std::max(hand_best, area);
    if (area >= options.full_coverage * nets.q_total) bases.push_back(f.t);
  }
  const RigidTransform unshift = shift.Inverse();
  const Box3 c_box = BoxOf(nets.c);
  const double tol = options.validation.merge_tolerance * nets.diag;
  for (const RigidTransform& base : bases)
    for (const RigidTransform& g : options.query_symmetries) {
      // g in qs's coordinates: shift * g * shift^-1.
      const RigidTransform t = base.Compose(shift.Compose(g).Compose(unshift));
      const int hand = t.rotation.determinant() < 0 ? 1 : 0;
      if (!(hand ? options.indirect : options.direct) || nets.Settles(best[hand]) ||
          !HandMatters(nets, hand, best))
        continue;
      bool known = false;
      for (const Found& f : *found) known = known || TransformDiscrepancy(f.t, t, c_box) <= tol;
      if (known) continue;
      if (CannotMatter(nets, t, best, std::min(options.prune_slack, options.composed_prune_slack)))
        continue;
      best[hand] = std::max(best[hand], ValidateSeeded(nets, t, found));
    }
}

void ValidateAlignments(MatchNets& nets, std::vector<Found>* found) {
  const ModelMatchOptions& options = nets.options;
  const SampleNet& qs = nets.qs;
  const double h = std::max(qs.spacing, nets.c.spacing);
  const PointGrid& c_grid = nets.CGrid(h);
  // A handedness is done when one of its transforms settles it: the
  // `mirrored` flag compares the two hands' best, so a match short of
  // full by more than handedness_margin is looked for among the
  // alignments too (a polarised axial capacitor's direct votes stopped at
  // its 180-degree near-symmetry, 0.964 of it, under its exact mirror
  // image's 0.996, and its moved copy came back mirrored).
  std::array<double, 2> best = BestAreas(nets, *found);
  const std::vector<ScoredAlignment> ranked =
      RankedAlignments(qs, nets.c, c_grid, h,
                       options.direct && !nets.Settles(best[0]) && HandMatters(nets, 0, best),
                       options.indirect && !nets.Settles(best[1]) && HandMatters(nets, 1, best));
  for (const ScoredAlignment& a : ranked) {
    const int hand = a.transform.rotation.determinant() < 0 ? 1 : 0;
    if (nets.Settles(best[hand]) || !HandMatters(nets, hand, best)) continue;
    if (CannotMatter(nets, a.transform, best, options.prune_slack)) continue;
    best[hand] = std::max(best[hand], ValidateSeeded(nets, a.transform, found));
  }
}

// The reported match of a merged transform: composed back with the query
// shift, classified, with its coverages, RMS and face groups.
ModelMatch MatchOfFound(const Found& f, const MatchNets& nets, const RigidTransform& shift,
                        double diag_q, double q_area, double c_area) {
  const SampleNet& q = nets.q;
  const SampleNet& c = nets.c;
  const ModelMatchOptions& options = nets.options;
  const ClassifyOptions out_classify{1e-3, 1e-3};
  ModelMatch mm;
  mm.transform = f.t.Compose(shift);
  mm.mirrored = mm.transform.rotation.determinant() < 0;
  mm.identity = !mm.mirrored && TransformDiscrepancy(mm.transform, RigidTransform{}, nets.q_box) <=
                                    options.validation.merge_tolerance * diag_q;
  mm.params = ClassifyIsometry(mm.transform, nets.c_info.centroid, nets.diag, out_classify);
  if (mm.identity) mm.params = IsometryParams{};
  mm.query_points = Distinct(f.fwd.a);
  mm.candidate_points = f.c_points;
  mm.coverage_query = q_area > 0 ? std::min(1.0, AreaOf(q, mm.query_points) / q_area) : 0.0;
  mm.coverage_candidate =
      c_area > 0 ? std::min(1.0, AreaOf(c, mm.candidate_points) / c_area) : 0.0;
  double ss = 0.0;
  for (double d : f.fwd.deviation) ss += d * d;
  mm.rms_deviation = f.fwd.deviation.empty() ? 0.0 : std::sqrt(ss / f.fwd.deviation.size());
  mm.votes = f.votes;
  mm.matches = FaceGroups(q, c, f.fwd);
  return mm;
}

}  // namespace

SampleNet NetFromPoints(std::vector<SamplePoint> points, double spacing, int32_t pairing_count,
                        uint64_t seed) {
  std::stable_sort(points.begin(), points.end(),
                   [](const SamplePoint& a, const SamplePoint& b) { return a.face < b.face; });
  SampleNet net;
  net.spacing = spacing;
  net.points = std::move(points);
  const int32_t n = net.size();
  std::vector<Vec3> pos(n);
  for (int32_t i = 0; i < n; ++i) pos[i] = net.points[i].position;
  const double grid_r = 1.8 * spacing, cross_r = 1.2 * spacing;
  // Directed edges (i, j) found from i, then symmetrised by sorting.
  std::vector<std::pair<int32_t, int32_t>> grid_edges, cross_edges;
  grid_edges.reserve(static_cast<size_t>(n) * 16);
  if (n > 0 && spacing > 0)
    LinksFromPoints(net, pos, grid_r, cross_r, &grid_edges, &cross_edges);
  for (auto* edges : {&grid_edges, &cross_edges}) {
    std::sort(edges->begin(), edges->end());
    edges->erase(std::unique(edges->begin(), edges->end()), edges->end());
  }
  StoreLinks(grid_edges, cross_edges, &net);
  StoreFaceRanges(&net);
  net.pairing = ChoosePairingSubset(net, pairing_count, seed);
  return net;
}

ModelMatchResult MatchModels(const SampleNet& q, const ModelInfo& q_info, const SampleNet& c,
                             const ModelInfo& c_info, const ModelMatchOptions& options) {
  ModelMatchResult result;
  const double diag_q = q_info.diagonal > 0 ? q_info.diagonal : 1.0;
  const double diag = std::max(diag_q, c_info.diagonal);
  if (q.size() == 0 || c.size() == 0) return result;
  const RigidTransform shift = QueryShift(diag);
  const SampleNet qs = Moved(q, shift);

  // Votes from pairing points, and from planar faces without one; a part
  // with neither gives no votes, and whole-part queries still try the
  // alignments.
  std::vector<Vote> votes;
  if (!q.pairing.empty()) votes = VotesBetween(qs, c, c_info, diag, options);
  if (options.face_votes) {
    const std::vector<PlanarFaceFrame> fq =
        PlanarFaceFrames(qs, /*umbilic_only=*/true, options.face_vote_options);
    if (!fq.empty()) {
      const std::vector<PlanarFaceFrame> fc =
          PlanarFaceFrames(c, /*umbilic_only=*/true, options.face_vote_options);
      const std::vector<Vote> fv =
          FaceVotesBetween(qs, fq, c, fc, c_info.centroid, diag, options.face_vote_options);
      votes.insert(votes.end(), fv.begin(), fv.end());
    }
  }
  result.vote_count = static_cast<int32_t>(votes.size());
  if (votes.empty() && !options.alignment) return result;
  const Consensus con = ConsensusOf(qs, votes, diag_q, options);
  const std::vector<int32_t> chosen = ChosenHypotheses(con, options);

  MatchNets nets{q, qs, c, q_info, c_info, options, diag, NetArea(q), BoxOf(q), {}, nullptr,
                 nullptr};
  nets.c_pos.resize(c.size());
  for (int32_t i = 0; i < c.size(); ++i) nets.c_pos[i] = c.points[i].position;
  std::vector<Found> found = ValidatedTransforms(nets, votes, con, chosen);
  // Q's self-maps first: a match composed with one lands exactly, where an
  // alignment of a degenerate inertia frame is a 5-degree step off.
  ValidateComposed(nets, shift, &found);
  if (options.alignment) {
    const size_t before = found.size();
    ValidateAlignments(nets, &found);
    if (found.size() > before) ValidateComposed(nets, shift, &found);
  }

  const double q_area = AreaOf(q, [&] {
    std::vector<int32_t> all(q.size());
    std::iota(all.begin(), all.end(), 0);
    return all;
  }());
  const double c_area = NetArea(c);
  for (const Found& f : found)
    result.matches.push_back(MatchOfFound(f, nets, shift, diag_q, q_area, c_area));
  result.grown = nets.grown;
  result.pruned = nets.pruned;
  std::sort(result.matches.begin(), result.matches.end(),
            [](const ModelMatch& a, const ModelMatch& b) {
              return a.coverage_query * a.coverage_candidate >
                     b.coverage_query * b.coverage_candidate;
            });
  return result;
}

}  // namespace isodex
