// PartStore over a PostgreSQL database (schema: docs/schema.md,
// "PostgreSQL"), reached through libpq with a connection URI. The same
// semantics as SqliteStore: one transaction per Put/Delete, the same row
// layout and blob encodings, every value read back range-checked. No libpq
// type here.
#ifndef ISODEX_STORAGE_PG_STORE_H_
#define ISODEX_STORAGE_PG_STORE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_store.h"

namespace isodex {

class PgConnection;

struct PgStoreOptions {
  // Open for reading only: Put and Delete fail, the session is read-only
  // (default_transaction_read_only), so it can point at a hot standby;
  // a schema older than kPgSchemaVersion is FailedPrecondition. Default
  // false.
  bool read_only = false;
  // Create the schema when the database has none. Ignored when read_only.
  // The database itself must exist. Default true.
  bool create = true;
};

// One connection. Not thread-safe: use one object per thread; any number
// of objects in any number of processes and hosts may share a database.
// Writers are serialised by a row lock taken first in every Put/Delete
// (the change counter): no two Puts of one part id race.
class PgStore : public PartStore {
 public:
  // Connects with `uri` (libpq: postgresql://user@host:port/db?...) and
  // migrates an older schema. Errors name the URI without its password:
  //  InvalidArgument     a URI libpq cannot parse
  //  Unavailable         the server cannot be reached
  //  PermissionDenied    login refused
  //  NotFound            no such database; no store and create off
  //  FailedPrecondition  another application's tables, a schema newer than
  //                      this code, or (read_only) one that needs migrating
  static absl::StatusOr<std::unique_ptr<PgStore>> Open(const std::string& uri,
                                                       const PgStoreOptions& options = {});
  ~PgStore() override;
  PgStore(const PgStore&) = delete;
  PgStore& operator=(const PgStore&) = delete;

  absl::Status Put(const PartRecord& record) override;
  absl::StatusOr<PartRecord> Get(const std::string& part_id) override;
  absl::StatusOr<PartSummary> GetSummary(const std::string& part_id) override;
  absl::StatusOr<PartSummary> GetSummaryByKey(int64_t key) override;
  absl::Status Delete(const std::string& part_id) override;
  absl::StatusOr<ListPage> List(const ListOptions& options) override;
  absl::StatusOr<std::vector<std::string>> FindBySha256(const std::string& sha256) override;
  absl::StatusOr<int64_t> Count(std::optional<PartStatus> status = std::nullopt) override;
  // store_state.changes, less the changes made through this object.
  absl::StatusOr<int64_t> ChangeCounter() override;
  absl::StatusOr<int32_t> VectorDims(VectorKind kind) override;
  absl::StatusOr<std::vector<ChunkStamp>> ListVectorChunks(VectorKind kind) override;
  absl::StatusOr<VectorChunk> ReadVectorChunk(VectorKind kind, int64_t key) override;
  // In one REPEATABLE READ snapshot: one or two statements per key instead
  // of four (no BEGIN/COMMIT of its own).
  absl::StatusOr<std::vector<VectorChunk>> ReadVectorChunks(
      VectorKind kind, const std::vector<int64_t>& keys) override;

  // VACUUM ANALYZE of the store's tables (isodex compact).
  absl::Status Vacuum();

  // The URI without its password.
  const std::string& name() const;
  // The connection, for the job table (index_jobs.h); storage/ only.
  PgConnection& connection();

 private:
  struct Impl;
  explicit PgStore(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_PG_STORE_H_
