// FindDuplicates (declared in query/similar_search.h): near-identical parts
// of a store, verified pair by pair.
#include <algorithm>
#include <map>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "query/similar_search.h"
#include "query/store_indexes.h"
#include "storage/vector_rows.h"

namespace isodex {
namespace {

// The indexed parts as (part id, store key), by part id.
using SortedParts = std::vector<std::pair<std::string, int64_t>>;

// A pair (i < j) verified near-identical, with the match i -> j.
struct Edge {
  int32_t i, j;
  bool mirrored;
  IsometryClass cls;
  double coverage;
};

// Union-find over the parts (path halving).
struct Components {
  explicit Components(int32_t n) : parent(n) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  int32_t Find(int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  std::vector<int32_t> parent;
};

// The records read for verification, cached by part id.
class RecordCache {
 public:
  explicit RecordCache(PartStore& store) : store_(store) {}
  absl::StatusOr<const PartRecord*> Get(const std::string& id) {
    auto it = cache_.find(id);
    if (it != cache_.end()) return &it->second;
    absl::StatusOr<PartRecord> r = store_.Get(id);
    if (!r.ok()) return r.status();
    return &cache_.emplace(id, *std::move(r)).first->second;
  }
  size_t size() const { return cache_.size(); }
  void Clear() { cache_.clear(); }

 private:
  PartStore& store_;
  std::map<std::string, PartRecord> cache_;
};

// The verified near-identical pairs (i, j > i) of part i and its nearest
// parts by global descriptor, joined in *components. The record cache is
// cleared past 64 records.
absl::Status AddVerifiedEdges(int32_t i, const SortedParts& parts,
                              const std::map<std::string, int32_t>& index_of,
                              const std::unordered_map<int64_t, std::string>& ids,
                              const VectorIndex& global, const DuplicateOptions& options,
                              RecordCache* records, Components* components,
                              std::vector<Edge>* edges) {
  absl::StatusOr<VectorChunk> chunk = global.GetChunk(parts[i].second);
  if (!chunk.ok() || chunk->rows() == 0) return absl::OkStatus();
  absl::StatusOr<std::vector<Neighbor>> nn = global.Knn(chunk->values, options.neighbours + 1);
  if (!nn.ok()) return nn.status();
  for (const Neighbor& nb : *nn) {
    if (nb.distance > options.max_descriptor_distance) continue;
    auto it = ids.find(RowKey(nb.id));
    if (it == ids.end()) continue;
    const int32_t j = index_of.at(it->second);
    if (j <= i) continue;
    absl::StatusOr<const PartRecord*> a = records->Get(parts[i].first);
    if (!a.ok()) return a.status();
    absl::StatusOr<const PartRecord*> b = records->Get(parts[j].first);
    if (!b.ok()) return b.status();
    absl::StatusOr<std::optional<SimilarResult>> r =
        VerifyCandidate(**a, {}, **b, MirroredMode::kInclude, options.similar);
    if (!r.ok()) return r.status();
    if (!*r) continue;
    const double cov = std::min((*r)->coverage_query, (*r)->coverage_candidate);
    if (cov < options.min_coverage) continue;
    edges->push_back({i, j, (*r)->mirrored, (*r)->cls, cov});
    components->parent[components->Find(i)] = components->Find(j);
  }
  if (records->size() > 64) records->Clear();
  return absl::OkStatus();
}

// One component's group: the first member (smallest id) as the root,
// handedness relative to it, propagated along the verified edges.
DuplicateGroup GroupOf(const std::vector<int32_t>& members, const SortedParts& parts,
                       const std::vector<Edge>& edges) {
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
  return g;
}

}  // namespace

absl::StatusOr<std::vector<DuplicateGroup>> FindDuplicates(PartStore& store,
                                                           const std::string& db_path,
                                                           const DuplicateOptions& options) {
  if (!(options.min_coverage >= 0.0 && options.min_coverage <= 1.0))
    return absl::InvalidArgumentError(
        absl::StrCat("min_coverage must be in [0, 1], got ", options.min_coverage));
  absl::StatusOr<VectorIndex> global =
      OpenIndexOfKind(store, db_path, VectorKind::kGlobalDescriptor);
  if (!global.ok()) return global.status();
  absl::StatusOr<std::unordered_map<int64_t, std::string>> ids = IndexedPartIds(store);
  if (!ids.ok()) return ids.status();
  SortedParts parts;
  for (const auto& [key, id] : *ids) parts.push_back({id, key});
  std::sort(parts.begin(), parts.end());
  std::map<std::string, int32_t> index_of;
  for (size_t i = 0; i < parts.size(); ++i) index_of[parts[i].first] = static_cast<int32_t>(i);
  const int32_t n = static_cast<int32_t>(parts.size());
  Components components(n);
  std::vector<Edge> edges;
  RecordCache records(store);
  for (int32_t i = 0; i < n && global->size() > 0; ++i) {
    if (absl::Status s = AddVerifiedEdges(i, parts, index_of, *ids, *global, options, &records,
                                          &components, &edges);
        !s.ok())
      return s;
  }
  std::map<int32_t, std::vector<int32_t>> comp;
  for (int32_t i = 0; i < n; ++i) comp[components.Find(i)].push_back(i);
  std::vector<DuplicateGroup> groups;
  for (auto& [root, members] : comp) {
    if (members.size() < 2) continue;
    groups.push_back(GroupOf(members, parts, edges));
  }
  return groups;
}

}  // namespace isodex
