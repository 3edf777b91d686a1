// The server's views of its store (internal to query/server): a pool of
// read connections, and the current similarity snapshot, rebuilt in the
// background when the store changes, by this server or by another process.
// No gRPC type.
#ifndef ISODEX_QUERY_SERVER_STORE_H_
#define ISODEX_QUERY_SERVER_STORE_H_

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/statusor.h"
#include "query/similar_search.h"
#include "storage/open_store.h"

namespace isodex {

// Read connections, one per concurrent call (a PartStore is one
// connection, not thread-safe), reused.
class StorePool {
 public:
  explicit StorePool(std::string path) : path_(std::move(path)) {}

  // A connection, given back to the pool on destruction.
  class Lease {
   public:
    Lease(StorePool* pool, std::unique_ptr<PartStore> store)
        : pool_(pool), store_(std::move(store)) {}
    Lease(Lease&&) = default;
    ~Lease() {
      if (store_) pool_->Release(std::move(store_));
    }
    PartStore& operator*() { return *store_; }
    PartStore* operator->() { return store_.get(); }

   private:
    StorePool* pool_;
    std::unique_ptr<PartStore> store_;
  };

  // A free connection, or a new read-only one; the store's open errors.
  absl::StatusOr<Lease> Acquire();

 private:
  void Release(std::unique_ptr<PartStore> s);
  std::string path_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<PartStore>> free_;
};

// The current snapshot of the descriptor indexes, swapped in atomically;
// calls in flight keep the snapshot they started with. It is rebuilt in
// the background after MarkStale (this server's own writes) and when the
// store's change counter (PartStore::ChangeCounter) moves: another
// process wrote to it.
class SearchHolder {
 public:
  // Polls the store every `refresh`.
  SearchHolder(std::string db_path, std::chrono::duration<double> refresh);
  ~SearchHolder() { Stop(); }

  // Builds the first snapshot (in the calling thread) and starts the
  // rebuild thread.
  void Start();
  void Stop();
  void MarkStale();
  // The snapshot, or why there is none (Unavailable).
  absl::StatusOr<std::shared_ptr<const SimilarSearch>> Get();

 private:
  void Rebuild();
  bool StoreChanged();
  void Loop();

  const std::string db_path_;
  const std::chrono::duration<double> refresh_;
  std::unique_ptr<PartStore> watch_;  // the connection polled for changes
  int64_t seen_ = -1;                   // its last change counter
  std::mutex mutex_;
  std::condition_variable cv_;
  std::shared_ptr<const SimilarSearch> current_;
  absl::Status error_ = absl::UnavailableError("the similarity indexes are being built");
  bool stale_ = false, stop_ = false;
  std::thread thread_;
};

}  // namespace isodex

#endif  // ISODEX_QUERY_SERVER_STORE_H_
