// The schema of the SQLite store as a chain of migrations keyed by
// PRAGMA user_version (docs/schema.md). Version v is reached by applying
// migrations 1..v in order, each in its own transaction together with the
// user_version update, so a failed migration leaves the previous version.
// A migration's SQL is history: never edit a released one, append a new
// one and raise kSchemaVersion.
#ifndef ISODEX_STORAGE_MIGRATIONS_H_
#define ISODEX_STORAGE_MIGRATIONS_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace isodex {

class Database;

struct Migration {
  int version = 0;  // the user_version after this migration
  std::string_view description;
  std::string_view sql;  // one or more statements
};

// The schema version this code reads and writes.
inline constexpr int kSchemaVersion = 4;
// PRAGMA application_id of isodex stores: "ISDX".
inline constexpr int64_t kApplicationId = 0x49534458;

// The real chain: versions 1..kSchemaVersion.
absl::Span<const Migration> SchemaMigrations();

// Brings `db` from its user_version to `target` with `chain` (versions
// 1..n, contiguous, ascending; else InvalidArgument). FailedPrecondition
// when the database is already past `target` (no downgrades); errors of a
// migration are returned with its version, that migration rolled back.
absl::Status Migrate(Database& db, absl::Span<const Migration> chain,
                     int target);

// For tests and tools: opens (creating) the SQLite file at `path`, applies
// Migrate(chain, target) and closes it. Does no other setup.
absl::Status MigrateFile(const std::string& path,
                         absl::Span<const Migration> chain, int target);

// "type name: sql" lines of every schema object of the file, sorted by
// name, then "user_version N": to compare migrated and fresh schemas.
absl::StatusOr<std::string> DumpSchema(const std::string& path);

}  // namespace isodex

#endif  // ISODEX_STORAGE_MIGRATIONS_H_
