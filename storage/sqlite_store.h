// PartStore over one SQLite file (schema: docs/schema.md). WAL journal, so
// readers in other processes keep working while one writer indexes;
// foreign keys on; one transaction per Put/Delete. No sqlite3 type here.
#ifndef ISODEX_STORAGE_SQLITE_STORE_H_
#define ISODEX_STORAGE_SQLITE_STORE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_store.h"

namespace isodex {

struct SqliteStoreOptions {
  // Open for reading only: Put and Delete fail, the file is never written,
  // and a schema older than kSchemaVersion is FailedPrecondition (it needs
  // one read-write open to migrate). Default false.
  bool read_only = false;
  // Create the file (and its schema) when missing. Ignored when read_only.
  // Default true.
  bool create = true;
  // How long a statement waits for another connection's lock before it
  // fails with Unavailable. Default 5 s: long enough for one Put of a big
  // part by another process.
  int32_t busy_timeout_ms = 5000;
  // Run PRAGMA quick_check on open (reads the whole file: O(size)); a
  // damaged file is then refused at open. Default false: corruption is
  // otherwise found by the operations that touch it (and CheckIntegrity).
  bool verify_on_open = false;
};

// One connection. Not thread-safe: use one object per thread (or lock);
// several objects, in one process or many, may share a file.
class SqliteStore : public PartStore {
 public:
  // Opens (or creates) the store at `path`, migrating an older schema.
  // Never changes a file it refuses:
  //  NotFound            the file is missing and create is off (or read_only)
  //  FailedPrecondition  not a SQLite file, a SQLite file that is not an
  //                      isodex store, a schema newer than this code, or
  //                      (read_only) one that needs migrating
  //  DataLoss            the file is damaged (truncated below the size its
  //                      header declares; with verify_on_open, any damage
  //                      quick_check finds)
  //  Unavailable         locked by another writer past busy_timeout_ms
  static absl::StatusOr<std::unique_ptr<SqliteStore>> Open(
      const std::string& path, const SqliteStoreOptions& options = {});

  ~SqliteStore() override;
  SqliteStore(const SqliteStore&) = delete;
  SqliteStore& operator=(const SqliteStore&) = delete;

  // After any DataLoss from SQLite, writes are refused with
  // FailedPrecondition for the life of this object: a damaged file is
  // reported, never written over.
  absl::Status Put(const PartRecord& record) override;
  absl::StatusOr<PartRecord> Get(const std::string& part_id) override;
  absl::StatusOr<PartSummary> GetSummary(const std::string& part_id) override;
  absl::StatusOr<PartSummary> GetSummaryByKey(int64_t key) override;
  absl::Status Delete(const std::string& part_id) override;
  absl::StatusOr<ListPage> List(const ListOptions& options) override;
  absl::StatusOr<std::vector<std::string>> FindBySha256(
      const std::string& sha256) override;
  absl::StatusOr<int64_t> Count(
      std::optional<PartStatus> status = std::nullopt) override;
  // PRAGMA data_version.
  absl::StatusOr<int64_t> ChangeCounter() override;
  absl::StatusOr<int32_t> VectorDims(VectorKind kind) override;
  absl::StatusOr<std::vector<ChunkStamp>> ListVectorChunks(
      VectorKind kind) override;
  absl::StatusOr<VectorChunk> ReadVectorChunk(VectorKind kind,
                                              int64_t key) override;

  // PRAGMA integrity_check and foreign_key_check: OK, or DataLoss listing
  // the first problems. Reports only; repairs nothing. O(file size).
  absl::Status CheckIntegrity();
  // Rebuilds the file without its free pages (VACUUM) and truncates the
  // write-ahead log: after many replacements (isodex compact). Needs no
  // other connection in a transaction.
  absl::Status Vacuum();

  const std::string& path() const;
  int32_t schema_version() const;

 private:
  struct Impl;
  explicit SqliteStore(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_SQLITE_STORE_H_
