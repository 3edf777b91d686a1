// The queries of PartStore that read the same way on either backend
// (sql_statement.h), shared by SqliteStore and PgStore; the caller owns
// any transaction. Internal to storage/.
#ifndef ISODEX_STORAGE_STORE_QUERIES_H_
#define ISODEX_STORAGE_STORE_QUERIES_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/part_store.h"
#include "storage/sql_statement.h"

namespace isodex {

// What Get would refuse as DataLoss, as InvalidArgument (PartStore::Put).
absl::Status ValidateRecord(const PartRecord& record);

// The dimension of `column` (global_dims or face_descriptor_dims) of any
// part other than `except_part`, 0 when none.
absl::StatusOr<int32_t> StoredDescriptorDims(SqlConnection& db, std::string_view column,
                                             const std::string& except_part);
// InvalidArgument when `record`'s descriptors differ in dimension from
// those the store holds for other parts.
absl::Status CheckDescriptorDims(SqlConnection& db, const PartRecord& record);

// The summary of the part with part_id = *text, or id = number when text
// is null. NotFound when absent.
absl::StatusOr<PartSummary> ReadSummaryWhere(SqlConnection& db, std::string_view where,
                                             const std::string* text, int64_t number);

absl::StatusOr<ListPage> ListParts(SqlConnection& db, const ListOptions& options);
absl::StatusOr<std::vector<std::string>> FindPartsBySha256(SqlConnection& db,
                                                           const std::string& sha256);
absl::StatusOr<int64_t> CountParts(SqlConnection& db, std::optional<PartStatus> status);
absl::StatusOr<int32_t> StoredVectorDims(SqlConnection& db, VectorKind kind);
absl::StatusOr<std::vector<ChunkStamp>> ListChunkStamps(SqlConnection& db, VectorKind kind);

}  // namespace isodex

#endif  // ISODEX_STORAGE_STORE_QUERIES_H_
