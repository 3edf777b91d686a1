#include "query/net_cache.h"

#include <algorithm>

#include "query/similar_search.h"

namespace isodex {

std::shared_ptr<const PreparedNet> PrepareNet(const PartRecord& record,
                                              int32_t max_points) {
  auto p = std::make_shared<PreparedNet>();
  p->net = ThinnedNetFromRecord(record, {}, 0, max_points);
  p->info = record.model;
  // The store's checks do not vouch for a symmetry's transform: one that
  // is not a finite rigid motion (a damaged record) is no self-map.
  auto rigid = [](const RigidTransform& t) {
    if (!t.rotation.allFinite() || !t.translation.allFinite()) return false;
    const Mat3 gram = t.rotation.transpose() * t.rotation;
    return (gram - Mat3::Identity()).cwiseAbs().maxCoeff() <= 1e-6;
  };
  std::vector<const Symmetry*> whole;
  for (const Symmetry& sym : record.detection.symmetries)
    if (sym.coverage >= kSelfMapCoverage && sym.coverage <= 1.0 + 1e-6 && rigid(sym.transform))
      whole.push_back(&sym);
  std::stable_sort(whole.begin(), whole.end(), [](const Symmetry* a, const Symmetry* b) {
    return a->coverage > b->coverage;
  });
  if (whole.size() > static_cast<size_t>(kMaxSelfMaps)) whole.resize(kMaxSelfMaps);
  for (const Symmetry* sym : whole) p->self_maps.push_back(sym->transform);
  p->bytes = static_cast<int64_t>(p->net.points.size() * sizeof(SamplePoint) +
                                  p->net.links.size() * sizeof(int32_t) +
                                  p->net.link_offsets.size() * sizeof(int32_t) +
                                  p->net.grid_link_count.size() +
                                  p->info.faces.size() * sizeof(FaceInfo) +
                                  p->info.adjacency.size() * 8 +
                                  p->self_maps.size() * sizeof(RigidTransform) + 512);
  return p;
}

std::shared_ptr<const PreparedNet> NetCache::Find(int64_t key,
                                                  const std::string& sha) {
  if (capacity_ <= 0) return nullptr;
  std::lock_guard<std::mutex> lock(mu_);
  auto it = map_.find(key);
  if (it == map_.end() || it->second->sha != sha) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->value;
}

void NetCache::Insert(int64_t key, const std::string& sha,
                      std::shared_ptr<const PreparedNet> value) {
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

}  // namespace isodex
