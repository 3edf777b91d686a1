#include "query/similar_search.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <list>
#include <map>
#include <mutex>
#include <numeric>
#include <random>
#include <set>
#include <thread>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/descriptors.h"
#include "core/model_match.h"
#include "core/pairing.h"
#include "storage/stored_index.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double SpacingOf(const PartRecord& r) {
  if (r.detection.spacing > 0) return r.detection.spacing;
  int64_t n = 0;
  for (const FaceSignatures& f : r.signatures) n += static_cast<int64_t>(f.points.size());
  return n > 0 && r.model.area > 0 ? std::sqrt(r.model.area / static_cast<double>(n)) : 1.0;
}

absl::Status CheckFaces(const PartRecord& r, const std::vector<int32_t>& faces,
                        const std::string& name) {
  const int32_t n = static_cast<int32_t>(r.model.faces.size());
  for (int32_t f : faces)
    if (f < 0 || f >= n)
      return absl::InvalidArgumentError(absl::StrCat(
          "face ", f, " out of range: ", name, " has ", n, " faces",
          n > 0 ? absl::StrCat(" (0-", n - 1, ")") : std::string()));
  return absl::OkStatus();
}

// Identical parts first (1.0), then moved (0.99) and mirrored (0.985)
// copies, then partial matches in proportion to their coverage; a loose
// fit costs up to 5% (half of it at an RMS deviation of 1% of the net
// spacing: exact copies fit to ~1e-6 h, a cap deformed by 3% to ~1e-2 h).
double Score(const ModelMatch& m, bool feature_query, double spacing) {
  const double cov = feature_query ? m.coverage_query
                                   : std::sqrt(m.coverage_query * m.coverage_candidate);
  const double r = m.rms_deviation / std::max(0.01 * spacing, 1e-12);
  const double fit = 1.0 / (1.0 + r * r);
  double s = cov * (0.95 + 0.05 * fit);
  if (!m.identity) s *= 0.99;
  if (m.mirrored) s *= 0.995;
  return std::clamp(s, 0.0, 1.0);
}

bool Admitted(const ModelMatch& m, MirroredMode mode) {
  switch (mode) {
    case MirroredMode::kInclude: return true;
    case MirroredMode::kExclude: return !m.mirrored;
    case MirroredMode::kOnly: return m.mirrored;
  }
  return true;
}

ModelInfo InfoOf(const ModelInfo& model, const SampleNet& net, const std::vector<int32_t>& faces) {
  ModelInfo info = model;
  if (faces.empty()) return info;
  // A feature query: the selected faces are the model.
  Box3 box;
  Vec3 c = Vec3::Zero();
  double area = 0.0;
  for (const SamplePoint& p : net.points) {
    box.Add(p.position);
    c += p.area * p.position;
    area += p.area;
  }
  info.bbox = box;
  info.diagonal = box.Diagonal() > 0 ? box.Diagonal() : model.diagonal;
  info.area = area;
  info.centroid = area > 0 ? Vec3(c / area) : model.centroid;
  return info;
}

std::optional<SimilarResult> BestMatch(const SampleNet& qnet, const ModelInfo& qinfo,
                                       bool feature_query, const std::string& cand_id,
                                       const SampleNet& cnet, const ModelInfo& cinfo,
                                       MirroredMode mode) {
  ModelMatchOptions mo;
  mo.direct = mode != MirroredMode::kOnly;
  mo.indirect = mode != MirroredMode::kExclude;
  // A direct copy outscores any mirror image of no more coverage.
  mo.stop_at_full = mode == MirroredMode::kInclude;
  const ModelMatchResult mr = MatchModels(qnet, qinfo, cnet, cinfo, mo);
  const double h = std::max(qnet.spacing, cnet.spacing);
  std::optional<SimilarResult> best;
  for (const ModelMatch& m : mr.matches) {
    if (!Admitted(m, mode)) continue;
    const double score = Score(m, feature_query, h);
    if (best && best->score >= score) continue;
    SimilarResult r;
    r.part_id = cand_id;
    r.score = score;
    r.cls = m.identity ? IsometryClass::kIdentity : m.params.cls;
    r.mirrored = m.mirrored;
    r.transform = m.transform;
    r.coverage_query = m.coverage_query;
    r.coverage_candidate = m.coverage_candidate;
    r.rms_deviation = m.rms_deviation;
    for (const FacePatchMatch& f : m.matches) r.matches.push_back({f.query_faces, f.candidate_faces});
    best = std::move(r);
  }
  return best;
}

// The points of a record's stored signatures (faces: all when empty), each
// standing for its face's area over the face's point count.
std::vector<SamplePoint> PointsFromRecord(const PartRecord& record,
                                          const std::vector<int32_t>& faces) {
  const std::set<int32_t> keep(faces.begin(), faces.end());
  std::vector<SamplePoint> points;
  for (const FaceSignatures& fs : record.signatures) {
    if (!keep.empty() && !keep.count(fs.face)) continue;
    if (fs.points.empty()) continue;
    const double area =
        fs.face >= 0 && fs.face < static_cast<int32_t>(record.model.faces.size())
            ? record.model.faces[fs.face].area / static_cast<double>(fs.points.size())
            : 0.0;
    for (const StoredSignature& s : fs.points) {
      SamplePoint p;
      p.position = s.position.cast<double>();
      p.normal = s.normal.cast<double>().normalized();
      p.t1 = s.t1.cast<double>();
      p.t1 = (p.t1 - p.t1.dot(p.normal) * p.normal).normalized();
      p.t2 = p.normal.cross(p.t1);
      p.k1 = s.k1;
      p.k2 = s.k2;
      p.umbilic = s.umbilic;
      p.face = fs.face;
      p.area = area;
      points.push_back(p);
    }
  }
  return points;
}

// Greedy Poisson-disk thinning per face (ThinnedNetFromRecord). Returns
// the kept points (areas adjusted) and sets *scale to sqrt(n / kept).
std::vector<SamplePoint> ThinPoints(std::vector<SamplePoint> points, int32_t max_points,
                                    uint64_t seed, double* scale) {
  *scale = 1.0;
  const int32_t n = static_cast<int32_t>(points.size());
  // Up to 1.1 max_points (what the thinning itself may leave): as stored.
  if (max_points <= 0 || n <= 1.1 * max_points) return points;
  double total = 0.0;
  for (const SamplePoint& p : points) total += p.area;
  if (!(total > 0)) return points;
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  // A maximal random disk packing holds about 0.7 / r^2 points per area;
  // on a regular stored grid the count jumps near the grid step, so r is
  // bisected, keeping the largest result of at most 1.1 max_points (or
  // the smallest one when none is).
  double r = std::sqrt(0.7 * total / max_points);
  double lo = 0.0, hi = 0.0;  // r keeping too many / too few (0: unknown)
  std::vector<int32_t> kept, best;
  for (int pass = 0; pass < 6; ++pass) {
    kept.clear();
    const double inv = 1.0 / r;
    std::unordered_map<int64_t, std::vector<int32_t>> grid;
    grid.reserve(static_cast<size_t>(2 * max_points));
    auto cell = [&](const Vec3& x, int k) { return static_cast<int64_t>(std::floor(x[k] * inv)); };
    auto key = [](int64_t x, int64_t y, int64_t z) {
      return ((x & 0x1FFFFF) << 42) | ((y & 0x1FFFFF) << 21) | (z & 0x1FFFFF);
    };
    const double r2 = r * r;
    for (int32_t i : order) {
      const Vec3& x = points[i].position;
      const int64_t cx = cell(x, 0), cy = cell(x, 1), cz = cell(x, 2);
      bool near = false;
      for (int64_t dx = -1; dx <= 1 && !near; ++dx)
        for (int64_t dy = -1; dy <= 1 && !near; ++dy)
          for (int64_t dz = -1; dz <= 1 && !near; ++dz) {
            auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
            if (it == grid.end()) continue;
            for (int32_t j : it->second)
              if (points[j].face == points[i].face &&
                  (points[j].position - x).squaredNorm() < r2) {
                near = true;
                break;
              }
          }
      if (near) continue;
      grid[key(cx, cy, cz)].push_back(i);
      kept.push_back(i);
    }
    const double ratio = static_cast<double>(kept.size()) / max_points;
    const bool fits = ratio <= 1.1;
    if (best.empty() || (fits && (best.size() > 1.1 * max_points || kept.size() > best.size())) ||
        (!fits && best.size() > 1.1 * max_points && kept.size() < best.size()))
      best = kept;
    if (fits && ratio >= 0.8) break;
    if (fits) hi = r; else lo = r;
    r = lo > 0 && hi > 0 ? 0.5 * (lo + hi) : r * std::sqrt(ratio);
  }
  kept = std::move(best);
  // Each face's area spread over its kept points.
  std::map<int32_t, std::pair<double, int32_t>> face_area;  // face -> (area, kept)
  for (const SamplePoint& p : points) face_area[p.face].first += p.area;
  std::sort(kept.begin(), kept.end());
  for (int32_t i : kept) face_area[points[i].face].second++;
  std::vector<SamplePoint> out;
  out.reserve(kept.size());
  for (int32_t i : kept) {
    SamplePoint p = points[i];
    const auto& fa = face_area[p.face];
    p.area = fa.first / std::max(1, fa.second);
    out.push_back(p);
  }
  *scale = std::sqrt(static_cast<double>(n) / std::max<size_t>(1, out.size()));
  return out;
}

// A part's verification net (no pairing subset) and its model info, as the
// net cache holds them.
struct Prepared {
  SampleNet net;
  ModelInfo info;
  int64_t bytes = 0;
};

std::shared_ptr<const Prepared> Prepare(const PartRecord& record, int32_t max_points) {
  auto p = std::make_shared<Prepared>();
  p->net = ThinnedNetFromRecord(record, {}, 0, max_points);
  p->info = record.model;
  p->bytes = static_cast<int64_t>(p->net.points.size() * sizeof(SamplePoint) +
                                  p->net.links.size() * sizeof(int32_t) +
                                  p->net.link_offsets.size() * sizeof(int32_t) +
                                  p->net.grid_link_count.size() +
                                  p->info.faces.size() * sizeof(FaceInfo) +
                                  p->info.adjacency.size() * 8 + 512);
  return p;
}

// A memory-bounded LRU of verification nets keyed by store key and content
// hash. Thread-safe.
class NetCache {
 public:
  explicit NetCache(int64_t capacity) : capacity_(capacity) {}
  std::shared_ptr<const Prepared> Find(int64_t key, const std::string& sha) {
    if (capacity_ <= 0) return nullptr;
    std::lock_guard<std::mutex> lock(mu_);
    auto it = map_.find(key);
    if (it == map_.end() || it->second->sha != sha) return nullptr;
    lru_.splice(lru_.begin(), lru_, it->second);
    return it->second->value;
  }
  void Insert(int64_t key, const std::string& sha, std::shared_ptr<const Prepared> value) {
    if (capacity_ <= 0 || !value || value->bytes > capacity_) return;
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = map_.find(key); it != map_.end()) {
      bytes_ -= it->second->value->bytes;
      lru_.erase(it->second);
      map_.erase(it);
    }
    lru_.push_front({key, sha, value});
    map_[key] = lru_.begin();
    bytes_ += value->bytes;
    while (bytes_ > capacity_ && !lru_.empty()) {
      bytes_ -= lru_.back().value->bytes;
      map_.erase(lru_.back().key);
      lru_.pop_back();
    }
  }

 private:
  struct Entry {
    int64_t key;
    std::string sha;
    std::shared_ptr<const Prepared> value;
  };
  const int64_t capacity_;
  std::mutex mu_;
  std::list<Entry> lru_;
  std::unordered_map<int64_t, std::list<Entry>::iterator> map_;
  int64_t bytes_ = 0;
};

// The query's net for verification: the prepared net of the whole part
// (restricted to `faces` when not empty) with its pairing subset.
SampleNet QueryNet(const Prepared& prepared, const std::vector<int32_t>& faces,
                   int32_t pairing_points) {
  if (faces.empty()) {
    SampleNet net = prepared.net;
    net.pairing = ChoosePairingSubset(net, pairing_points, 1);
    return net;
  }
  const std::set<int32_t> keep(faces.begin(), faces.end());
  std::vector<SamplePoint> points;
  for (const SamplePoint& p : prepared.net.points)
    if (keep.count(p.face)) points.push_back(p);
  return NetFromPoints(std::move(points), prepared.net.spacing, pairing_points);
}

// Runs f(i) for i in [0, n) on up to `threads` threads (the caller's among
// them).
template <typename F>
void ParallelFor(int32_t n, int32_t threads, F f) {
  const int32_t t = std::max(1, std::min(threads, n));
  if (t <= 1) {
    for (int32_t i = 0; i < n; ++i) f(i);
    return;
  }
  std::atomic<int32_t> next{0};
  auto work = [&] {
    for (int32_t i = next++; i < n; i = next++) f(i);
  };
  std::vector<std::thread> pool;
  for (int32_t k = 1; k < t; ++k) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

class IndexedSearch : public SimilarSearch {
 public:
  IndexedSearch(VectorIndex global, VectorIndex face, std::unordered_map<int64_t, std::string> ids,
                SimilarOptions options)
      : global_(std::move(global)),
        face_(std::move(face)),
        ids_(std::move(ids)),
        options_(options),
        cache_(std::make_unique<NetCache>(options.net_cache_bytes)) {
    for (const auto& [key, id] : ids_) keys_[id] = key;
  }

  absl::StatusOr<SimilarResponse> Find(const SimilarQuery& query,
                                       PartStore& store) const override {
    const bool by_id = !query.part_id.empty();
    if (by_id == (query.uploaded != nullptr))
      return absl::InvalidArgumentError(
          "a similar query needs exactly one of a part id and an uploaded model");
    if (query.top_k < 1 || query.top_k > 1000)
      return absl::InvalidArgumentError(
          absl::StrCat("top_k must be in [1, 1000], got ", query.top_k));
    if (!(query.min_score >= 0.0 && query.min_score <= 1.0))
      return absl::InvalidArgumentError(
          absl::StrCat("min_score must be in [0, 1], got ", query.min_score));
    if (query.candidates != 0 && (query.candidates < query.top_k || query.candidates > 1000))
      return absl::InvalidArgumentError(absl::StrCat(
          "candidates must be 0 or in [top_k, 1000] = [", query.top_k, ", 1000], got ",
          query.candidates));
    // A stored query is read by its summary and the index snapshot's
    // descriptors; its full record (signatures) only when its net is not
    // cached or its descriptors are not in the snapshot.
    PartRecord stored;
    std::optional<PartRecord> full;
    const PartRecord* q = query.uploaded;
    std::string name = "the uploaded model";
    PartSummary qsum;
    if (by_id) {
      absl::StatusOr<PartSummary> sum = store.GetSummary(query.part_id);
      if (!sum.ok()) {
        if (absl::IsNotFound(sum.status()))
          return absl::NotFoundError(absl::StrCat("unknown part '", query.part_id, "'"));
        return sum.status();
      }
      qsum = *sum;
      name = absl::StrCat("part '", query.part_id, "'");
      stored.part_id = sum->part_id;
      stored.status = sum->status;
      stored.error = sum->error;
      stored.model.faces.resize(sum->face_count);
      for (int32_t f = 0; f < sum->face_count; ++f) stored.model.faces[f].index = f;
      if (absl::StatusOr<VectorChunk> g = global_.GetChunk(sum->key); g.ok())
        stored.descriptors.global = g->values;
      if (absl::StatusOr<VectorChunk> fc = face_.GetChunk(sum->key);
          fc.ok() && fc->rows() == sum->face_count) {
        for (int64_t r = 0; r < fc->rows(); ++r)
          stored.descriptors.per_face.emplace_back(fc->values.begin() + r * fc->dims,
                                                   fc->values.begin() + (r + 1) * fc->dims);
      }
      q = &stored;
      if (stored.status != PartStatus::kIndexed)
        return absl::FailedPreconditionError(
            absl::StrCat(name, " failed indexing: ", stored.error));
    }
    auto load_query = [&]() -> absl::Status {
      if (!by_id || full) return absl::OkStatus();
      absl::StatusOr<PartRecord> got = store.Get(query.part_id);
      if (!got.ok()) {
        if (absl::IsNotFound(got.status()))
          return absl::NotFoundError(absl::StrCat("unknown part '", query.part_id, "'"));
        return got.status();
      }
      full = *std::move(got);
      return absl::OkStatus();
    };
    if (absl::Status s = CheckFaces(*q, query.faces, name); !s.ok()) return s;
    std::vector<int32_t> faces = query.faces;
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());

    SimilarResponse response;
    response.query_part_id = query.part_id;
    response.faces = faces;
    const auto t0 = Clock::now();
    PartDescriptors desc = q->descriptors;
    if (desc.global.empty() || desc.per_face.size() != q->model.faces.size()) {
      if (by_id) {
        if (absl::Status s = load_query(); !s.ok()) return s;
        desc = full->descriptors;
        if ((desc.global.empty() || desc.per_face.size() != full->model.faces.size()) &&
            !full->signatures.empty())
          desc = DescriptorsFromRecord(*full);
      } else if (!q->signatures.empty()) {
        desc = DescriptorsFromRecord(*q);
      }
    }
    const int32_t want = query.candidates > 0
                             ? query.candidates
                             : std::max(options_.verify_candidates, query.top_k);
    int64_t self_key = -1;
    if (by_id)
      if (auto it = keys_.find(query.part_id); it != keys_.end()) self_key = it->second;
    std::vector<std::pair<double, int64_t>> ranked;  // (distance, key)
    if (faces.empty()) {
      if (global_.size() > 0 && static_cast<int32_t>(desc.global.size()) == global_.dims()) {
        absl::StatusOr<std::vector<Neighbor>> nn = global_.Knn(desc.global, want + 1);
        if (!nn.ok()) return nn.status();
        for (const Neighbor& n : *nn)
          if (RowKey(n.id) != self_key) ranked.push_back({n.distance, RowKey(n.id)});
      }
    } else if (face_.size() > 0) {
      if (absl::Status s = RankByFaces(desc, faces, self_key, want, &ranked); !s.ok()) return s;
    }
    if (static_cast<int32_t>(ranked.size()) > want) ranked.resize(want);
    const auto t1 = Clock::now();
    response.rank_ms = Ms(t0, t1);

    if (query.rank_only) {
      for (const auto& [distance, key] : ranked) {
        auto it = ids_.find(key);
        if (it == ids_.end()) continue;
        response.ranked_part_ids.push_back(it->second);
        response.ranked_distances.push_back(distance);
      }
      return response;
    }

    // The query's net: cached for a stored part (by its key and hash).
    std::shared_ptr<const Prepared> qprep;
    if (by_id) {
      qprep = cache_->Find(qsum.key, qsum.sha256);
      if (!qprep) {
        if (absl::Status s = load_query(); !s.ok()) return s;
        qprep = Prepare(*full, options_.max_verify_points);
        if (full->sha256 == qsum.sha256) cache_->Insert(qsum.key, qsum.sha256, qprep);
      }
    } else {
      qprep = Prepare(*q, options_.max_verify_points);
    }
    const SampleNet qnet = QueryNet(*qprep, faces, options_.query_pairing_points);
    const ModelInfo qinfo = InfoOf(qprep->info, qnet, faces);

    // Candidates: summaries, the area bound, cached nets or full records
    // (read here: the store connection is this thread's), then verified on
    // the pool.
    struct Task {
      std::string id;
      double distance = 0.0;
      int64_t key = 0;
      std::string sha;
      std::shared_ptr<const Prepared> prep;
      std::optional<PartRecord> record;
      std::optional<SimilarResult> result;
    };
    std::vector<Task> tasks;
    for (const auto& [distance, key] : ranked) {
      absl::StatusOr<PartSummary> s = store.GetSummaryByKey(key);
      if (!s.ok()) continue;  // removed since the snapshot
      response.ranked_part_ids.push_back(s->part_id);
      response.ranked_distances.push_back(distance);
      // Score <= coverage <= what the areas allow (a patch of Q maps onto
      // one of C of the same area; 10% slack for the borders).
      if (query.min_score > 0 && qinfo.area > 0 && s->area > 0) {
        const double ratio = 1.1 * s->area / qinfo.area;
        const double bound = faces.empty() ? std::sqrt(std::min({1.0, ratio, 1.21 / ratio}))
                                           : std::min(1.0, ratio);
        if (bound < query.min_score) continue;
      }
      Task t;
      t.id = s->part_id;
      t.distance = distance;
      t.key = s->key;
      t.sha = s->sha256;
      t.prep = cache_->Find(s->key, s->sha256);
      if (!t.prep) {
        absl::StatusOr<PartRecord> cand = store.Get(t.id);
        if (!cand.ok()) {
          if (absl::IsNotFound(cand.status())) continue;
          return cand.status();
        }
        if (cand->status != PartStatus::kIndexed) continue;
        t.record = *std::move(cand);
      }
      tasks.push_back(std::move(t));
    }
    ParallelFor(static_cast<int32_t>(tasks.size()), options_.verify_threads, [&](int32_t i) {
      Task& t = tasks[i];
      if (!t.prep) {
        t.prep = Prepare(*t.record, options_.max_verify_points);
        if (t.record->sha256 == t.sha) cache_->Insert(t.key, t.sha, t.prep);
        t.record.reset();
      }
      t.result = BestMatch(qnet, qinfo, !faces.empty(), t.id, t.prep->net, t.prep->info,
                           query.mirrored);
    });
    for (Task& t : tasks) {
      if (!t.result || t.result->score < query.min_score) continue;
      t.result->descriptor_distance = t.distance;
      response.results.push_back(*std::move(t.result));
    }
    std::stable_sort(response.results.begin(), response.results.end(),
                     [](const SimilarResult& a, const SimilarResult& b) {
                       return a.score > b.score;
                     });
    if (static_cast<int32_t>(response.results.size()) > query.top_k)
      response.results.resize(query.top_k);
    for (size_t i = 0; i < response.results.size(); ++i)
      response.results[i].rank = static_cast<int32_t>(i + 1);
    response.verify_ms = Ms(t1, Clock::now());
    return response;
  }

  const VectorIndex& global() const { return global_; }
  const std::unordered_map<int64_t, std::string>& ids() const { return ids_; }

 private:
  // Face queries: per query face the nearest face descriptors; a part's
  // distance is an area-weighted median over the query faces of its best
  // face's distance (a face it lacks counts as the farthest distance seen,
  // plus one).
  absl::Status RankByFaces(const PartDescriptors& desc, const std::vector<int32_t>& faces,
                           int64_t self_key, int32_t want,
                           std::vector<std::pair<double, int64_t>>* ranked) const {
    const size_t nf = faces.size();
    // key -> slot; per slot nf best distances (infinity: not seen).
    std::unordered_map<int64_t, int32_t> slot;
    std::vector<int64_t> slot_key;
    std::vector<double> best;
    const double kNone = std::numeric_limits<double>::infinity();
    double worst = 0.0;
    for (size_t k = 0; k < nf; ++k) {
      const int32_t f = faces[k];
      if (f >= static_cast<int32_t>(desc.per_face.size()) ||
          static_cast<int32_t>(desc.per_face[f].size()) != face_.dims())
        continue;
      absl::StatusOr<std::vector<Neighbor>> nn =
          face_.Knn(desc.per_face[f], options_.face_neighbours);
      if (!nn.ok()) return nn.status();
      for (const Neighbor& n : *nn) {
        const int64_t key = RowKey(n.id);
        if (key == self_key) continue;
        worst = std::max(worst, static_cast<double>(n.distance));
        auto [it, added] = slot.try_emplace(key, static_cast<int32_t>(slot_key.size()));
        if (added) {
          slot_key.push_back(key);
          best.resize(best.size() + nf, kNone);
        }
        double& b = best[static_cast<size_t>(it->second) * nf + k];
        b = std::min(b, static_cast<double>(n.distance));
      }
    }
    // An area-weighted median: the query faces in order of distance, the
    // best ones making up half of the query's area, their area-weighted
    // mean distance. Small faces of a part sampled coarsely (a feature
    // inside a larger part gets fewer points, a small fillet none) have
    // noisy descriptors or none, and must not hide it. Face areas come
    // from the descriptors (0.5 ln area, core/descriptors.h).
    std::vector<double> area(nf, 1.0);
    double total = 0.0;
    for (size_t k = 0; k < nf; ++k) {
      if (faces[k] < static_cast<int32_t>(desc.per_face.size()) &&
          desc.per_face[faces[k]].size() > 11)
        area[k] = std::exp(2.0 * desc.per_face[faces[k]][11]);
      total += area[k];
    }
    std::vector<std::pair<double, double>> per_face(nf);  // (distance, area)
    ranked->reserve(slot_key.size());
    for (size_t s = 0; s < slot_key.size(); ++s) {
      for (size_t k = 0; k < nf; ++k) {
        const double b = best[s * nf + k];
        per_face[k] = {b == kNone ? worst + 1.0 : b, area[k]};
      }
      std::sort(per_face.begin(), per_face.end());
      double d = 0.0, a = 0.0;
      for (const auto& [dist, ar] : per_face) {
        d += dist * ar;
        a += ar;
        if (a >= 0.5 * total) break;
      }
      ranked->push_back({a > 0 ? d / a : worst + 1.0, slot_key[s]});
    }
    if (static_cast<int32_t>(ranked->size()) > want) {
      std::partial_sort(ranked->begin(), ranked->begin() + want, ranked->end());
      ranked->resize(want);
    } else {
      std::sort(ranked->begin(), ranked->end());
    }
    return absl::OkStatus();
  }

  VectorIndex global_, face_;
  std::unordered_map<int64_t, std::string> ids_;
  std::unordered_map<std::string, int64_t> keys_;
  SimilarOptions options_;
  std::unique_ptr<NetCache> cache_;
};

absl::StatusOr<VectorIndex> OpenKind(PartStore& store, const std::string& db_path,
                                     VectorKind kind) {
  absl::StatusOr<int32_t> dims = store.VectorDims(kind);
  if (!dims.ok()) return dims.status();
  if (*dims == 0) return VectorIndex(0, VectorFeatureTag(kind));
  absl::StatusOr<OpenedIndex> opened = OpenStoredIndex(store, kind, IndexPathFor(db_path, kind));
  if (!opened.ok()) return opened.status();
  return std::move(opened->index);
}

absl::StatusOr<std::unordered_map<int64_t, std::string>> PartIds(PartStore& store) {
  std::unordered_map<int64_t, std::string> ids;
  ListOptions lo;
  lo.page_size = kMaxPageSize;
  lo.status = PartStatus::kIndexed;
  while (true) {
    absl::StatusOr<ListPage> page = store.List(lo);
    if (!page.ok()) return page.status();
    for (const PartSummary& s : page->parts) ids[s.key] = s.part_id;
    if (page->next_page_token.empty()) break;
    lo.page_token = page->next_page_token;
  }
  return ids;
}

}  // namespace

SampleNet NetFromRecord(const PartRecord& record, const std::vector<int32_t>& faces,
                        int32_t pairing_points) {
  return NetFromPoints(PointsFromRecord(record, faces), SpacingOf(record), pairing_points);
}

SampleNet ThinnedNetFromRecord(const PartRecord& record, const std::vector<int32_t>& faces,
                               int32_t pairing_points, int32_t max_points, uint64_t seed) {
  double scale = 1.0;
  std::vector<SamplePoint> points =
      ThinPoints(PointsFromRecord(record, faces), max_points, seed, &scale);
  return NetFromPoints(std::move(points), SpacingOf(record) * scale, pairing_points);
}

PartDescriptors DescriptorsFromRecord(const PartRecord& record) {
  const SampleNet net = NetFromRecord(record, {}, 0);
  Descriptors d = ComputeDescriptors(net, record.model);
  PartDescriptors out;
  out.global = std::move(d.global);
  out.per_face = std::move(d.per_face);
  return out;
}

absl::StatusOr<std::optional<SimilarResult>> VerifyCandidate(const PartRecord& query,
                                                             const std::vector<int32_t>& faces,
                                                             const PartRecord& candidate,
                                                             MirroredMode mirrored,
                                                             const SimilarOptions& options) {
  if (absl::Status s = CheckFaces(query, faces, absl::StrCat("part '", query.part_id, "'"));
      !s.ok())
    return s;
  std::vector<int32_t> f = faces;
  std::sort(f.begin(), f.end());
  f.erase(std::unique(f.begin(), f.end()), f.end());
  const std::shared_ptr<const Prepared> qprep = Prepare(query, options.max_verify_points);
  const SampleNet qnet = QueryNet(*qprep, f, options.query_pairing_points);
  const ModelInfo qinfo = InfoOf(qprep->info, qnet, f);
  const std::shared_ptr<const Prepared> cprep = Prepare(candidate, options.max_verify_points);
  return BestMatch(qnet, qinfo, !f.empty(), candidate.part_id, cprep->net, cprep->info, mirrored);
}

absl::StatusOr<std::unique_ptr<SimilarSearch>> OpenSimilarSearch(PartStore& store,
                                                                 const std::string& db_path,
                                                                 const SimilarOptions& options) {
  if (options.verify_candidates < 1)
    return absl::InvalidArgumentError("verify_candidates must be >= 1");
  absl::StatusOr<VectorIndex> global = OpenKind(store, db_path, VectorKind::kGlobalDescriptor);
  if (!global.ok()) return global.status();
  absl::StatusOr<VectorIndex> face = OpenKind(store, db_path, VectorKind::kFaceDescriptor);
  if (!face.ok()) return face.status();
  absl::StatusOr<std::unordered_map<int64_t, std::string>> ids = PartIds(store);
  if (!ids.ok()) return ids.status();
  return std::unique_ptr<SimilarSearch>(new IndexedSearch(
      *std::move(global), *std::move(face), *std::move(ids), options));
}

absl::StatusOr<std::vector<DuplicateGroup>> FindDuplicates(PartStore& store,
                                                           const std::string& db_path,
                                                           const DuplicateOptions& options) {
  if (!(options.min_coverage >= 0.0 && options.min_coverage <= 1.0))
    return absl::InvalidArgumentError(
        absl::StrCat("min_coverage must be in [0, 1], got ", options.min_coverage));
  absl::StatusOr<VectorIndex> global = OpenKind(store, db_path, VectorKind::kGlobalDescriptor);
  if (!global.ok()) return global.status();
  absl::StatusOr<std::unordered_map<int64_t, std::string>> ids = PartIds(store);
  if (!ids.ok()) return ids.status();
  std::vector<std::pair<std::string, int64_t>> parts;
  for (const auto& [key, id] : *ids) parts.push_back({id, key});
  std::sort(parts.begin(), parts.end());
  std::map<std::string, int32_t> index_of;
  for (size_t i = 0; i < parts.size(); ++i) index_of[parts[i].first] = static_cast<int32_t>(i);
  const int32_t n = static_cast<int32_t>(parts.size());
  std::vector<int32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  // Edges (i < j) verified near-identical, with the match i -> j.
  struct Edge {
    int32_t i, j;
    bool mirrored;
    IsometryClass cls;
    double coverage;
  };
  std::vector<Edge> edges;
  std::map<std::string, PartRecord> cache;
  auto record = [&](const std::string& id) -> absl::StatusOr<const PartRecord*> {
    auto it = cache.find(id);
    if (it != cache.end()) return &it->second;
    absl::StatusOr<PartRecord> r = store.Get(id);
    if (!r.ok()) return r.status();
    return &cache.emplace(id, *std::move(r)).first->second;
  };
  for (int32_t i = 0; i < n && global->size() > 0; ++i) {
    absl::StatusOr<VectorChunk> chunk = global->GetChunk(parts[i].second);
    if (!chunk.ok() || chunk->rows() == 0) continue;
    absl::StatusOr<std::vector<Neighbor>> nn =
        global->Knn(chunk->values, options.neighbours + 1);
    if (!nn.ok()) return nn.status();
    for (const Neighbor& nb : *nn) {
      if (nb.distance > options.max_descriptor_distance) continue;
      auto it = ids->find(RowKey(nb.id));
      if (it == ids->end()) continue;
      const int32_t j = index_of[it->second];
      if (j <= i) continue;
      absl::StatusOr<const PartRecord*> a = record(parts[i].first);
      if (!a.ok()) return a.status();
      absl::StatusOr<const PartRecord*> b = record(parts[j].first);
      if (!b.ok()) return b.status();
      absl::StatusOr<std::optional<SimilarResult>> r =
          VerifyCandidate(**a, {}, **b, MirroredMode::kInclude, options.similar);
      if (!r.ok()) return r.status();
      if (!*r) continue;
      const double cov = std::min((*r)->coverage_query, (*r)->coverage_candidate);
      if (cov < options.min_coverage) continue;
      edges.push_back({i, j, (*r)->mirrored, (*r)->cls, cov});
      parent[find(i)] = find(j);
    }
    if (cache.size() > 64) cache.clear();
  }
  // Members of each component, the first (smallest id) as the root;
  // handedness relative to it, propagated along the verified edges.
  std::map<int32_t, std::vector<int32_t>> comp;
  for (int32_t i = 0; i < n; ++i) comp[find(i)].push_back(i);
  std::vector<DuplicateGroup> groups;
  for (auto& [root, members] : comp) {
    if (members.size() < 2) continue;
    std::map<int32_t, std::pair<bool, const Edge*>> seen;
    seen[members.front()] = {false, nullptr};
    bool grew = true;
    while (grew) {
      grew = false;
      for (const Edge& e : edges) {
        const bool hi = seen.count(e.i), hj = seen.count(e.j);
        if (hi == hj) continue;
        const int32_t from = hi ? e.i : e.j, to = hi ? e.j : e.i;
        seen[to] = {seen[from].first != e.mirrored, &e};
        grew = true;
      }
    }
    DuplicateGroup g;
    for (int32_t m : members) {
      DuplicateMember d;
      d.part_id = parts[m].first;
      auto it = seen.find(m);
      if (it != seen.end() && it->second.second) {
        d.mirrored = it->second.first;
        d.cls = it->second.second->cls;
        d.coverage = it->second.second->coverage;
      } else {
        d.coverage = 1.0;
      }
      g.members.push_back(d);
    }
    groups.push_back(std::move(g));
  }
  return groups;
}

}  // namespace isodex
