// The schema of the PostgreSQL store (docs/schema.md, "PostgreSQL") as a
// chain of migrations recorded in the table schema_version (one row per
// applied version). Each step runs in its own transaction, under an
// advisory lock so that processes opening a new database together apply
// it once. A released step's SQL is history: append, never edit.
// Internal to storage/.
#ifndef ISODEX_STORAGE_PG_SCHEMA_H_
#define ISODEX_STORAGE_PG_SCHEMA_H_

#include <cstdint>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace isodex {

class PgConnection;

// The schema version this code reads and writes.
inline constexpr int kPgSchemaVersion = 3;

// The version of the database's schema: 0 when it holds no isodex store.
// FailedPrecondition when it holds a table `parts` but no schema_version
// (another application's tables).
absl::StatusOr<int> PgSchemaVersion(PgConnection& conn);

// Brings the schema to kPgSchemaVersion. FailedPrecondition when it is
// newer; a failed step is rolled back and returned with its version.
absl::Status MigratePg(PgConnection& conn);

}  // namespace isodex

#endif  // ISODEX_STORAGE_PG_SCHEMA_H_
