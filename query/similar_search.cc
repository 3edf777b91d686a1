#include "query/similar_search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/descriptors.h"
#include "core/model_match.h"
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

ModelInfo InfoOf(const PartRecord& r, const SampleNet& net, const std::vector<int32_t>& faces) {
  ModelInfo info = r.model;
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
  info.diagonal = box.Diagonal() > 0 ? box.Diagonal() : r.model.diagonal;
  info.area = area;
  info.centroid = area > 0 ? Vec3(c / area) : r.model.centroid;
  return info;
}

std::optional<SimilarResult> BestMatch(const PartRecord& query, const SampleNet& qnet,
                                       const ModelInfo& qinfo, bool feature_query,
                                       const PartRecord& cand, MirroredMode mode,
                                       const SimilarOptions& options) {
  const SampleNet cnet = NetFromRecord(cand, {}, 0);
  ModelMatchOptions mo;
  mo.direct = mode != MirroredMode::kOnly;
  mo.indirect = mode != MirroredMode::kExclude;
  // A direct copy outscores any mirror image of no more coverage.
  mo.stop_at_full = mode == MirroredMode::kInclude;
  const ModelMatchResult mr = MatchModels(qnet, qinfo, cnet, cand.model, mo);
  const double h = std::max(qnet.spacing, cnet.spacing);
  std::optional<SimilarResult> best;
  for (const ModelMatch& m : mr.matches) {
    if (!Admitted(m, mode)) continue;
    const double score = Score(m, feature_query, h);
    if (best && best->score >= score) continue;
    SimilarResult r;
    r.part_id = cand.part_id;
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

class IndexedSearch : public SimilarSearch {
 public:
  IndexedSearch(VectorIndex global, VectorIndex face, std::unordered_map<int64_t, std::string> ids,
                SimilarOptions options)
      : global_(std::move(global)),
        face_(std::move(face)),
        ids_(std::move(ids)),
        options_(options) {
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
    PartRecord stored;
    const PartRecord* q = query.uploaded;
    std::string name = "the uploaded model";
    if (by_id && query.rank_only) {
      // The ranking touches no geometry: the summary for the checks, the
      // descriptors from the index snapshot.
      absl::StatusOr<PartSummary> sum = store.GetSummary(query.part_id);
      if (!sum.ok()) {
        if (absl::IsNotFound(sum.status()))
          return absl::NotFoundError(absl::StrCat("unknown part '", query.part_id, "'"));
        return sum.status();
      }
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
    } else if (by_id) {
      absl::StatusOr<PartRecord> got = store.Get(query.part_id);
      if (!got.ok()) {
        if (absl::IsNotFound(got.status()))
          return absl::NotFoundError(absl::StrCat("unknown part '", query.part_id, "'"));
        return got.status();
      }
      stored = *std::move(got);
      q = &stored;
      name = absl::StrCat("part '", query.part_id, "'");
      if (stored.status != PartStatus::kIndexed)
        return absl::FailedPreconditionError(
            absl::StrCat(name, " failed indexing: ", stored.error));
    }
    if (absl::Status s = CheckFaces(*q, query.faces, name); !s.ok()) return s;
    std::vector<int32_t> faces = query.faces;
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());

    SimilarResponse response;
    response.query_part_id = query.part_id;
    response.faces = faces;
    const auto t0 = Clock::now();
    PartDescriptors desc = q->descriptors;
    if ((desc.global.empty() || desc.per_face.size() != q->model.faces.size()) &&
        !q->signatures.empty())
      desc = DescriptorsFromRecord(*q);
    const int32_t want = std::max(options_.verify_candidates, query.top_k);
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
      // Per query face the nearest face descriptors; a part's distance is
      // the sum over the query faces of its best face's distance (a face
      // it lacks counts as the farthest distance seen, plus one).
      std::map<int64_t, std::map<int32_t, double>> best;  // key -> query face -> d
      double worst = 0.0;
      for (int32_t f : faces) {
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
          auto& m = best[key];
          auto it = m.find(f);
          if (it == m.end() || n.distance < it->second) m[f] = n.distance;
        }
      }
      // An area-weighted median: the query faces in order of distance, the
      // best ones making up half of the query's area, their area-weighted
      // mean distance. Small faces of a part sampled coarsely (a feature
      // inside a larger part gets fewer points, a small fillet none) have
      // noisy descriptors or none, and must not hide it. Face areas come
      // from the descriptors (0.5 ln area, core/descriptors.h).
      std::vector<double> area(faces.size(), 1.0);
      double total = 0.0;
      for (size_t k = 0; k < faces.size(); ++k) {
        if (faces[k] < static_cast<int32_t>(desc.per_face.size()) &&
            desc.per_face[faces[k]].size() > 11)
          area[k] = std::exp(2.0 * desc.per_face[faces[k]][11]);
        total += area[k];
      }
      std::vector<std::pair<double, double>> per_face;  // (distance, area)
      for (const auto& [key, m] : best) {
        per_face.clear();
        for (size_t k = 0; k < faces.size(); ++k) {
          auto it = m.find(faces[k]);
          per_face.push_back({it == m.end() ? worst + 1.0 : it->second, area[k]});
        }
        std::sort(per_face.begin(), per_face.end());
        double d = 0.0, a = 0.0;
        for (const auto& [dist, ar] : per_face) {
          d += dist * ar;
          a += ar;
          if (a >= 0.5 * total) break;
        }
        ranked.push_back({a > 0 ? d / a : worst + 1.0, key});
      }
      std::sort(ranked.begin(), ranked.end());
      if (static_cast<int32_t>(ranked.size()) > want) ranked.resize(want);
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
    const SampleNet qnet = NetFromRecord(*q, faces, options_.query_pairing_points);
    const ModelInfo qinfo = InfoOf(*q, qnet, faces);
    for (const auto& [distance, key] : ranked) {
      auto it = ids_.find(key);
      std::string id;
      if (it != ids_.end()) {
        id = it->second;
      } else {
        absl::StatusOr<PartSummary> s = store.GetSummaryByKey(key);
        if (!s.ok()) continue;  // removed since the snapshot
        id = s->part_id;
      }
      response.ranked_part_ids.push_back(id);
      response.ranked_distances.push_back(distance);
      absl::StatusOr<PartRecord> cand = store.Get(id);
      if (!cand.ok()) {
        if (absl::IsNotFound(cand.status())) continue;
        return cand.status();
      }
      std::optional<SimilarResult> r =
          BestMatch(*q, qnet, qinfo, !faces.empty(), *cand, query.mirrored, options_);
      if (!r || r->score < query.min_score) continue;
      r->descriptor_distance = distance;
      response.results.push_back(*std::move(r));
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
  VectorIndex global_, face_;
  std::unordered_map<int64_t, std::string> ids_;
  std::unordered_map<std::string, int64_t> keys_;
  SimilarOptions options_;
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
  return NetFromPoints(std::move(points), SpacingOf(record), pairing_points);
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
  const SampleNet qnet = NetFromRecord(query, f, options.query_pairing_points);
  const ModelInfo qinfo = InfoOf(query, qnet, f);
  return BestMatch(query, qnet, qinfo, !f.empty(), candidate, mirrored, options);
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
