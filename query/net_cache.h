// The verification nets of parts and their memory-bounded LRU cache
// (internal to query/similar_search).
#ifndef ISODEX_QUERY_NET_CACHE_H_
#define ISODEX_QUERY_NET_CACHE_H_

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/isometry.h"
#include "core/model_info.h"
#include "core/sample_net.h"
#include "storage/part_record.h"

namespace isodex {

// A part's verification net (no pairing subset) and its model info, as the
// net cache holds them; `bytes` their approximate memory.
struct PreparedNet {
  SampleNet net;
  ModelInfo info;
  // The transforms of the part's detected symmetries that map at least
  // kSelfMapCoverage of it, largest coverage first, at most kMaxSelfMaps
  // (ModelMatchOptions::query_symmetries of a whole-part query); a
  // transform that is not a finite rigid motion is left out.
  std::vector<RigidTransform> self_maps;
  int64_t bytes = 0;
};

inline constexpr double kSelfMapCoverage = 0.9;
inline constexpr int32_t kMaxSelfMaps = 16;

// The record's net thinned to about max_points (ThinnedNetFromRecord, no
// pairing subset) with its model info and self-maps.
std::shared_ptr<const PreparedNet> PrepareNet(const PartRecord& record,
                                              int32_t max_points);

// A memory-bounded LRU of verification nets keyed by store key and content
// hash. Thread-safe. A capacity <= 0 caches nothing.
class NetCache {
 public:
  explicit NetCache(int64_t capacity) : capacity_(capacity) {}
  // The net cached for `key` with hash `sha` (now the most recent), or
  // null.
  std::shared_ptr<const PreparedNet> Find(int64_t key, const std::string& sha);
  // Caches `value` for (key, sha), replacing the key's entry, evicting the
  // least recent entries beyond the capacity. A value larger than the
  // capacity is not cached.
  void Insert(int64_t key, const std::string& sha,
              std::shared_ptr<const PreparedNet> value);

 private:
  struct Entry {
    int64_t key;
    std::string sha;
    std::shared_ptr<const PreparedNet> value;
  };
  const int64_t capacity_;
  std::mutex mu_;
  std::list<Entry> lru_;
  std::unordered_map<int64_t, std::list<Entry>::iterator> map_;
  int64_t bytes_ = 0;
};

}  // namespace isodex

#endif  // ISODEX_QUERY_NET_CACHE_H_
