#include "query/server_store.h"

#include <cstdio>

#include "absl/strings/str_cat.h"

namespace isodex {

absl::StatusOr<StorePool::Lease> StorePool::Acquire() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!free_.empty()) {
      std::unique_ptr<PartStore> s = std::move(free_.back());
      free_.pop_back();
      return Lease(this, std::move(s));
    }
  }
  OpenStoreOptions options;
  options.read_only = true;
  options.create = false;
  absl::StatusOr<std::unique_ptr<PartStore>> s = OpenPartStore(path_, options);
  if (!s.ok()) return s.status();
  return Lease(this, *std::move(s));
}

void StorePool::Release(std::unique_ptr<PartStore> s) {
  std::lock_guard<std::mutex> lock(mutex_);
  free_.push_back(std::move(s));
}

SearchHolder::SearchHolder(std::string db_path, std::chrono::duration<double> refresh)
    : db_path_(std::move(db_path)), refresh_(refresh) {}

void SearchHolder::Start() {
  OpenStoreOptions options;
  options.read_only = true;
  options.create = false;
  if (absl::StatusOr<std::unique_ptr<PartStore>> w = OpenPartStore(db_path_, options); w.ok())
    watch_ = *std::move(w);
  StoreChanged();  // the counter the first snapshot is built at
  Rebuild();
  thread_ = std::thread([this] { Loop(); });
}

void SearchHolder::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void SearchHolder::MarkStale() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stale_ = true;
  }
  cv_.notify_all();
}

absl::StatusOr<std::shared_ptr<const SimilarSearch>> SearchHolder::Get() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (current_) return current_;
  return error_;
}

// Whether the change counter moved since the last call (the first call
// only records it). Called by Start and the rebuild thread only.
bool SearchHolder::StoreChanged() {
  if (!watch_) return false;
  absl::StatusOr<int64_t> counter = watch_->ChangeCounter();
  if (!counter.ok()) return false;
  const bool changed = seen_ >= 0 && *counter != seen_;
  seen_ = *counter;
  return changed;
}

void SearchHolder::Rebuild() {
  absl::Status error;
  std::shared_ptr<const SimilarSearch> fresh;
  // A database server: read-only (it may be a replica); a SQLite file as
  // before, read-write (its index files are written beside it).
  OpenStoreOptions options;
  options.read_only = IsPostgresUri(db_path_);
  options.create = false;
  absl::StatusOr<std::unique_ptr<PartStore>> store = OpenPartStore(db_path_, options);
  if (store.ok()) {
    absl::StatusOr<std::unique_ptr<SimilarSearch>> s = OpenSimilarSearch(**store, db_path_);
    if (s.ok())
      fresh = std::shared_ptr<const SimilarSearch>(std::move(*s));
    else
      error = s.status();
  } else {
    error = store.status();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (fresh) {
    current_ = std::move(fresh);
  } else {
    error_ = absl::UnavailableError(
        absl::StrCat("the similarity indexes are not available: ", error.message()));
    std::fprintf(stderr, "isodex serve: %s\n", std::string(error_.message()).c_str());
  }
}

void SearchHolder::Loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    cv_.wait_for(lock, refresh_, [&] { return stop_ || stale_; });
    if (stop_) return;
    lock.unlock();
    const bool changed = StoreChanged();  // read before the rebuild: no change is missed
    lock.lock();
    if (!stale_ && !changed) continue;
    stale_ = false;
    lock.unlock();
    Rebuild();
    lock.lock();
  }
}

}  // namespace isodex
