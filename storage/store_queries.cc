#include "storage/store_queries.h"

#include <memory>
#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "storage/record_checks.h"
#include "storage/sql_rows.h"

namespace isodex {
namespace {

// Page tokens: web-safe base64 of "p1:" + the last part id of the page.
constexpr absl::string_view kTokenPrefix = "p1:";

std::string EncodePageToken(const std::string& last_part_id) {
  return absl::WebSafeBase64Escape(absl::StrCat(kTokenPrefix, last_part_id));
}

absl::StatusOr<std::string> DecodePageToken(const std::string& token) {
  std::string raw;
  if (!absl::WebSafeBase64Unescape(token, &raw) ||
      absl::string_view(raw).substr(0, kTokenPrefix.size()) != kTokenPrefix ||
      raw.size() == kTokenPrefix.size())
    return absl::InvalidArgumentError(absl::StrCat("invalid page token '", token, "'"));
  return raw.substr(kTokenPrefix.size());
}

}  // namespace

absl::Status ValidateRecord(const PartRecord& r) {
  if (r.part_id.empty()) return absl::InvalidArgumentError("part_id must not be empty");
  if (r.status != PartStatus::kIndexed && r.status != PartStatus::kFailed)
    return absl::InvalidArgumentError("unknown part status");
  const absl::Status ranges = CheckRecordRanges(r);
  if (!ranges.ok()) return absl::InvalidArgumentError(ranges.message());
  return absl::OkStatus();
}

absl::StatusOr<int32_t> StoredDescriptorDims(SqlConnection& db, std::string_view column,
                                             const std::string& except_part) {
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> stmt,
                          db.PrepareRows(absl::StrCat("SELECT ", Sv(column), " FROM parts WHERE ",
                                                      Sv(column),
                                                      " > 0 AND part_id <> ? LIMIT 1")));
  ISODEX_RETURN_IF_ERROR(stmt->BindText(1, except_part));
  ISODEX_ASSIGN_OR_RETURN(bool row, stmt->Step());
  return row ? static_cast<int32_t>(stmt->ColumnInt(0)) : 0;
}

absl::Status CheckDescriptorDims(SqlConnection& db, const PartRecord& record) {
  const int32_t face_dims =
      record.descriptors.per_face.empty()
          ? 0
          : static_cast<int32_t>(record.descriptors.per_face.front().size());
  struct DimCheck {
    std::string_view column, what;
    int32_t dims;
  };
  const DimCheck checks[] = {
      {"global_dims", "global descriptor", static_cast<int32_t>(record.descriptors.global.size())},
      {"face_descriptor_dims", "face descriptor", face_dims}};
  for (const DimCheck& c : checks) {
    if (c.dims == 0) continue;
    ISODEX_ASSIGN_OR_RETURN(int32_t stored, StoredDescriptorDims(db, c.column, record.part_id));
    if (stored != 0 && stored != c.dims)
      return absl::InvalidArgumentError(absl::StrCat("part ", record.part_id, ": ", Sv(c.what),
                                                     " of dimension ", c.dims,
                                                     ", the store holds dimension ", stored));
  }
  return absl::OkStatus();
}

absl::StatusOr<PartSummary> ReadSummaryWhere(SqlConnection& db, std::string_view where,
                                             const std::string* text, int64_t number) {
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> stmt,
      db.PrepareRows(absl::StrCat("SELECT ", kSummaryColumns, " FROM parts WHERE ", Sv(where))));
  if (text != nullptr) {
    ISODEX_RETURN_IF_ERROR(stmt->BindText(1, *text));
  } else {
    ISODEX_RETURN_IF_ERROR(stmt->BindInt(1, number));
  }
  ISODEX_ASSIGN_OR_RETURN(bool row, stmt->Step());
  if (!row)
    return absl::NotFoundError(text != nullptr ? absl::StrCat("no part '", *text, "'")
                                               : absl::StrCat("no part with key ", number));
  Reader r(*stmt);
  return ReadSummary(r);
}

absl::StatusOr<ListPage> ListParts(SqlConnection& db, const ListOptions& options) {
  if (options.page_size < 1 || options.page_size > kMaxPageSize)
    return absl::InvalidArgumentError(absl::StrCat("page size ", options.page_size,
                                                   " outside [1, ", kMaxPageSize, "]"));
  std::string after;
  if (!options.page_token.empty()) {
    ISODEX_ASSIGN_OR_RETURN(after, DecodePageToken(options.page_token));
  }
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> stmt,
      db.PrepareRows(absl::StrCat("SELECT ", kSummaryColumns, " FROM parts WHERE part_id > ?",
                                  options.status ? " AND status = ?" : "",
                                  " ORDER BY part_id LIMIT ", options.page_size + 1)));
  ISODEX_RETURN_IF_ERROR(stmt->BindText(1, after));
  if (options.status) {
    ISODEX_RETURN_IF_ERROR(stmt->BindText(2, PartStatusName(*options.status)));
  }
  ListPage page;
  while (true) {
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt->Step());
    if (!row) break;
    if (static_cast<int32_t>(page.parts.size()) == options.page_size) {
      page.next_page_token = EncodePageToken(page.parts.back().part_id);
      break;
    }
    Reader r(*stmt);
    ISODEX_ASSIGN_OR_RETURN(PartSummary s, ReadSummary(r));
    page.parts.push_back(std::move(s));
  }
  return page;
}

absl::StatusOr<std::vector<std::string>> FindPartsBySha256(SqlConnection& db,
                                                           const std::string& sha256) {
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> stmt,
      db.PrepareRows("SELECT part_id FROM parts WHERE sha256 = ? ORDER BY part_id"));
  ISODEX_RETURN_IF_ERROR(stmt->BindText(1, sha256));
  std::vector<std::string> ids;
  while (true) {
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt->Step());
    if (!row) break;
    ids.push_back(stmt->ColumnText(0));
  }
  return ids;
}

absl::StatusOr<int64_t> CountParts(SqlConnection& db, std::optional<PartStatus> status) {
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> stmt,
                          db.PrepareRows(status ? "SELECT count(*) FROM parts WHERE status = ?"
                                                : "SELECT count(*) FROM parts"));
  if (status) {
    ISODEX_RETURN_IF_ERROR(stmt->BindText(1, PartStatusName(*status)));
  }
  ISODEX_ASSIGN_OR_RETURN(bool row, stmt->Step());
  if (!row) return absl::InternalError("count returned no row");
  return stmt->ColumnInt(0);
}

absl::StatusOr<int32_t> StoredVectorDims(SqlConnection& db, VectorKind kind) {
  switch (kind) {
    case VectorKind::kSignature:
      return kSignatureDims;
    case VectorKind::kGlobalDescriptor:
      return StoredDescriptorDims(db, "global_dims", "");
    case VectorKind::kFaceDescriptor:
      return StoredDescriptorDims(db, "face_descriptor_dims", "");
  }
  return absl::InvalidArgumentError("unknown vector kind");
}

absl::StatusOr<std::vector<ChunkStamp>> ListChunkStamps(SqlConnection& db, VectorKind kind) {
  std::string_view sql;
  switch (kind) {
    case VectorKind::kSignature:
      sql =
          "SELECT id, signature_hash, signature_rows FROM parts WHERE "
          "signature_rows > 0 ORDER BY id";
      break;
    case VectorKind::kGlobalDescriptor:
      sql = "SELECT id, global_hash, 1 FROM parts WHERE global_dims > 0 ORDER BY id";
      break;
    case VectorKind::kFaceDescriptor:
      sql =
          "SELECT id, face_descriptor_hash, face_descriptor_rows FROM parts "
          "WHERE face_descriptor_rows > 0 ORDER BY id";
      break;
  }
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> stmt, db.PrepareRows(sql));
  std::vector<ChunkStamp> stamps;
  while (true) {
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt->Step());
    if (!row) break;
    stamps.push_back({stmt->ColumnInt(0), IntToHash(stmt->ColumnInt(1)), stmt->ColumnInt(2)});
  }
  return stamps;
}

}  // namespace isodex
