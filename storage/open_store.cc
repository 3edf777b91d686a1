#include "storage/open_store.h"

#include "absl/strings/match.h"
#include "storage/pg_db.h"
#include "storage/pg_store.h"
#include "storage/sqlite_store.h"

namespace isodex {

bool IsPostgresUri(const std::string& db) {
  return absl::StartsWith(db, "postgresql://") || absl::StartsWith(db, "postgres://");
}

std::string StoreDisplayName(const std::string& db) {
  return IsPostgresUri(db) ? RedactPgUri(db) : db;
}

absl::StatusOr<std::unique_ptr<PartStore>> OpenPartStore(const std::string& db,
                                                         const OpenStoreOptions& options) {
  if (IsPostgresUri(db)) {
    PgStoreOptions o;
    o.read_only = options.read_only;
    o.create = options.create;
    absl::StatusOr<std::unique_ptr<PgStore>> s = PgStore::Open(db, o);
    if (!s.ok()) return s.status();
    return std::unique_ptr<PartStore>(std::move(*s));
  }
  SqliteStoreOptions o;
  o.read_only = options.read_only;
  o.create = options.create;
  absl::StatusOr<std::unique_ptr<SqliteStore>> s = SqliteStore::Open(db, o);
  if (!s.ok()) return s.status();
  return std::unique_ptr<PartStore>(std::move(*s));
}

absl::Status CompactStore(PartStore& store) {
  if (auto* pg = dynamic_cast<PgStore*>(&store)) return pg->Vacuum();
  if (auto* sqlite = dynamic_cast<SqliteStore*>(&store)) return sqlite->Vacuum();
  return absl::UnimplementedError("this store cannot be compacted");
}

absl::Status CheckStoreIntegrity(PartStore& store) {
  if (auto* sqlite = dynamic_cast<SqliteStore*>(&store)) return sqlite->CheckIntegrity();
  return absl::OkStatus();
}

}  // namespace isodex
