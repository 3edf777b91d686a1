// Opens the store named by a --db argument: a PostgreSQL database when it
// is a connection URI (postgresql:// or postgres://), else a SQLite file.
#ifndef ISODEX_STORAGE_OPEN_STORE_H_
#define ISODEX_STORAGE_OPEN_STORE_H_

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_store.h"

namespace isodex {

struct OpenStoreOptions {
  // As SqliteStoreOptions / PgStoreOptions: no writes, no migration, and
  // (PostgreSQL) a read-only session that a hot standby accepts.
  bool read_only = false;
  // Create the store (file or schema) when missing. Ignored when read_only.
  bool create = true;
};

// True for "postgresql://..." and "postgres://...".
bool IsPostgresUri(const std::string& db);

// `db` for messages: a URI without its password, a path as it is.
std::string StoreDisplayName(const std::string& db);

// SqliteStore::Open or PgStore::Open with the matching options; their
// errors (naming the database, never its password).
absl::StatusOr<std::unique_ptr<PartStore>> OpenPartStore(const std::string& db,
                                                         const OpenStoreOptions& options = {});

// Reclaims free space: SQLite VACUUM and WAL truncation, PostgreSQL VACUUM
// ANALYZE. FailedPrecondition for a read-only store.
absl::Status CompactStore(PartStore& store);
// A full consistency check where the backend has one (SQLite
// integrity_check); OK on PostgreSQL, whose constraints are enforced by
// the server.
absl::Status CheckStoreIntegrity(PartStore& store);

}  // namespace isodex

#endif  // ISODEX_STORAGE_OPEN_STORE_H_
