// The shared work of one indexing batch run by several `isodex index`
// processes on one PostgreSQL store (docs/scale.md): a row per part id in
// index_jobs, claimed with SELECT ... FOR UPDATE SKIP LOCKED under a lease
// that the claiming process renews (Heartbeat). A process that dies stops
// renewing; once its lease has expired its jobs are claimed again. Jobs
// are keyed by part id, so machines that see the files under other paths
// share one batch. No libpq type here.
#ifndef ISODEX_STORAGE_INDEX_JOBS_H_
#define ISODEX_STORAGE_INDEX_JOBS_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace isodex {

class PgConnection;

struct IndexJobRow {
  std::string part_id;
  int64_t size_hint = 0;  // file bytes: larger jobs are claimed first
};

// The batch as every process sees it.
struct IndexBatchState {
  int64_t total = 0;
  int64_t done = 0;
  int64_t pending = 0;  // never claimed, or handed back
  int64_t running = 0;  // claimed under a live lease
  int64_t expired = 0;  // claimed, lease expired: claimable again
  int32_t indexers = 0;  // processes holding live leases
};

class IndexJobs {
 public:
  // Connects to the store `uri` (its own connection; the schema must be
  // current: open a PgStore first). `owner` names this process in the
  // table (host:pid); `lease_s` > 0 is how long a claim lives without a
  // heartbeat. The connection's errors (PgStore::Open).
  static absl::StatusOr<std::unique_ptr<IndexJobs>> Open(const std::string& uri,
                                                         std::string owner, double lease_s);
  ~IndexJobs();
  IndexJobs(const IndexJobs&) = delete;
  IndexJobs& operator=(const IndexJobs&) = delete;

  // Joins batch `batch` (a digest of its part ids and detector version):
  // creates its rows when it is new; when every job of it is done (a
  // rerun), makes them all pending again, so that the rerun checks every
  // file (unchanged ones are skipped by the indexer's sha256 rule).
  // Serialised per batch. InvalidArgument when a row's part id is empty.
  absl::Status Join(const std::string& batch, const std::vector<IndexJobRow>& rows);

  // Up to `n` jobs (part ids), pending or with an expired lease, now
  // claimed by this process: the largest claimable ones (by size_hint),
  // returned sorted by part id. Empty when none is claimable.
  absl::StatusOr<std::vector<std::string>> Claim(int32_t n);
  // The job's outcome is stored: marks it done. False when this process no
  // longer held it (its lease expired and another process claimed it).
  absl::StatusOr<bool> Finish(const std::string& part_id, std::string_view outcome);
  // Renews the leases of every job this process holds.
  absl::Status Heartbeat();
  absl::StatusOr<IndexBatchState> State();

  double lease_s() const { return lease_s_; }
  const std::string& owner() const { return owner_; }

 private:
  IndexJobs(std::unique_ptr<PgConnection> conn, std::string name, std::string owner,
            double lease_s);
  absl::Status Note(absl::Status s) const;

  std::unique_ptr<PgConnection> conn_;
  std::string name_;  // the redacted URI
  std::string owner_;
  double lease_s_;
  std::string batch_;
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_INDEX_JOBS_H_
