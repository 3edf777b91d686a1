// The rows of one part in the schema (docs/schema.md), for either backend: inserting a
// record, reading it back, reading its vector chunk. Internal to storage/;
// the caller owns the transaction (one per Put or Get).
#ifndef ISODEX_STORAGE_PART_ROWS_H_
#define ISODEX_STORAGE_PART_ROWS_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_record.h"
#include "storage/sql_statement.h"
#include "storage/vector_rows.h"

namespace isodex {

// Inserts `record` (validated by the caller; no row of its part_id may
// exist) and sets *key to its new store key. ResourceExhausted when keys
// reach kMaxPartKey; constraint violations are InvalidArgument.
absl::Status InsertPartRows(SqlConnection& db, const PartRecord& record,
                            int64_t* key);

// The record stored under part_id. NotFound when absent, DataLoss when a
// row or blob does not decode or contradicts another.
absl::StatusOr<PartRecord> ReadPartRows(SqlConnection& db,
                                        const std::string& part_id);

// The chunk of `kind` of the part stored under `key`, checked against its
// stamp. NotFound when no part has that key; DataLoss on a mismatch.
absl::StatusOr<VectorChunk> ReadChunkRows(SqlConnection& db, VectorKind kind,
                                          int64_t key);

}  // namespace isodex

#endif  // ISODEX_STORAGE_PART_ROWS_H_
