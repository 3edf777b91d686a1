#include "storage/sqlite_store.h"

#include <sqlite3.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <utility>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "storage/migrations.h"
#include "storage/part_rows.h"
#include "storage/record_checks.h"
#include "storage/sqlite_db.h"
#include "storage/sqlite_rows.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// --- File checks done before SQLite touches the file ---

constexpr char kSqliteMagic[] = "SQLite format 3";  // + NUL: 16 bytes
constexpr size_t kSqliteHeaderBytes = 100;

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) |
         (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

// FailedPrecondition when the existing, non-empty file is not SQLite;
// DataLoss when it is shorter than its header declares.
absl::Status CheckFileHeader(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    return absl::FailedPreconditionError(
        absl::StrCat("store path is not a regular file: ", path));
  const uintmax_t size = fs::file_size(path, ec);
  if (ec)
    return absl::UnavailableError(
        absl::StrCat("cannot stat ", path, ": ", ec.message()));
  if (size == 0) return absl::OkStatus();  // SQLite's empty database
  unsigned char header[kSqliteHeaderBytes] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(header), sizeof header);
  const size_t got = static_cast<size_t>(in.gcount());
  if (got < sizeof kSqliteMagic ||
      std::memcmp(header, kSqliteMagic, sizeof kSqliteMagic) != 0)
    return absl::FailedPreconditionError(
        absl::StrCat("not a SQLite database (bad header): ", path));
  if (got < kSqliteHeaderBytes)
    return absl::DataLossError(
        absl::StrCat("SQLite database truncated inside its header (", size,
                     " bytes): ", path));
  uint32_t page_size = (uint32_t{header[16]} << 8) | header[17];
  if (page_size == 1) page_size = 65536;
  const uint32_t change_counter = BigEndian32(header + 24);
  const uint32_t page_count = BigEndian32(header + 28);
  const uint32_t valid_for = BigEndian32(header + 92);
  // The in-header size is only meaningful when valid_for matches.
  if (page_count > 0 && change_counter == valid_for &&
      size < uint64_t{page_size} * page_count)
    return absl::DataLossError(
        absl::StrCat("SQLite database truncated: its header declares ",
                     page_count, " pages of ", page_size,
                     " bytes, the file has ", size, " bytes: ", path));
  return absl::OkStatus();
}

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
    return absl::InvalidArgumentError(
        absl::StrCat("invalid page token '", token, "'"));
  return raw.substr(kTokenPrefix.size());
}

// What Get would refuse as DataLoss is refused here as InvalidArgument.
absl::Status ValidateRecord(const PartRecord& r) {
  if (r.part_id.empty())
    return absl::InvalidArgumentError("part_id must not be empty");
  if (r.status != PartStatus::kIndexed && r.status != PartStatus::kFailed)
    return absl::InvalidArgumentError("unknown part status");
  const absl::Status ranges = CheckRecordRanges(r);
  if (!ranges.ok()) return absl::InvalidArgumentError(ranges.message());
  return absl::OkStatus();
}

}  // namespace

struct SqliteStore::Impl {
  std::string path;
  SqliteStoreOptions options;
  Database db;
  int32_t schema_version = 0;
  bool damaged = false;

  Impl(std::string p, SqliteStoreOptions o, Database d)
      : path(std::move(p)), options(o), db(std::move(d)) {}

  // Remembers DataLoss so that writes are refused afterwards.
  void Remember(const absl::Status& s) {
    if (s.code() == absl::StatusCode::kDataLoss) damaged = true;
  }
  // Damage is reported with the file it was found in.
  absl::Status Note(absl::Status s) {
    Remember(s);
    if (s.code() != absl::StatusCode::kDataLoss) return s;
    return absl::DataLossError(
        absl::StrCat("store damaged: ", path, ": ", s.message()));
  }
  template <typename T>
  absl::StatusOr<T> Note(absl::StatusOr<T> s) {
    if (s.ok()) return s;
    return Note(s.status());
  }

  absl::Status CheckWritable() const {
    if (options.read_only)
      return absl::FailedPreconditionError(
          absl::StrCat("store opened read-only: ", path));
    if (damaged)
      return absl::FailedPreconditionError(
          absl::StrCat("store refuses writes after finding damage: ", path));
    return absl::OkStatus();
  }

  absl::StatusOr<int32_t> DescriptorDims(std::string_view column,
                                         const std::string& except_part) {
    ISODEX_ASSIGN_OR_RETURN(
        Statement stmt,
        db.Prepare(absl::StrCat("SELECT ", Sv(column), " FROM parts WHERE ",
                                Sv(column), " > 0 AND part_id <> ? LIMIT 1")));
    ISODEX_RETURN_IF_ERROR(stmt.BindText(1, except_part));
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
    return row ? static_cast<int32_t>(stmt.ColumnInt(0)) : 0;
  }

  absl::Status PutLocked(const PartRecord& record);
  absl::StatusOr<PartSummary> SummaryWhere(std::string_view where,
                                           const std::string* text,
                                           int64_t number);
};

// --- Put ---

absl::Status SqliteStore::Impl::PutLocked(const PartRecord& record) {
  const int32_t face_dims =
      record.descriptors.per_face.empty()
          ? 0
          : static_cast<int32_t>(record.descriptors.per_face.front().size());
  ISODEX_ASSIGN_OR_RETURN(
      Transaction txn, Transaction::Begin(db, Transaction::Mode::kImmediate));
  struct DimCheck {
    std::string_view column, what;
    int32_t dims;
  };
  const DimCheck checks[] = {
      {"global_dims", "global descriptor",
       static_cast<int32_t>(record.descriptors.global.size())},
      {"face_descriptor_dims", "face descriptor", face_dims}};
  for (const DimCheck& c : checks) {
    if (c.dims == 0) continue;
    ISODEX_ASSIGN_OR_RETURN(int32_t stored,
                            DescriptorDims(c.column, record.part_id));
    if (stored != 0 && stored != c.dims)
      return absl::InvalidArgumentError(absl::StrCat(
          "part ", record.part_id, ": ", Sv(c.what), " of dimension ", c.dims,
          ", the store holds dimension ", stored));
  }
  {
    ISODEX_ASSIGN_OR_RETURN(Statement del,
                            db.Prepare("DELETE FROM parts WHERE part_id = ?"));
    ISODEX_RETURN_IF_ERROR(del.BindText(1, record.part_id));
    ISODEX_RETURN_IF_ERROR(del.Run());
  }
  int64_t key = 0;
  ISODEX_RETURN_IF_ERROR(InsertPartRows(db, record, &key));
  return txn.Commit();
}

// --- Get ---

absl::StatusOr<PartSummary> SqliteStore::Impl::SummaryWhere(
    std::string_view where, const std::string* text, int64_t number) {
  ISODEX_ASSIGN_OR_RETURN(
      Statement stmt,
      db.Prepare(absl::StrCat("SELECT ", kSummaryColumns, " FROM parts WHERE ",
                              Sv(where))));
  if (text != nullptr) {
    ISODEX_RETURN_IF_ERROR(stmt.BindText(1, *text));
  } else {
    ISODEX_RETURN_IF_ERROR(stmt.BindInt(1, number));
  }
  ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
  if (!row)
    return absl::NotFoundError(text != nullptr
                                   ? absl::StrCat("no part '", *text, "'")
                                   : absl::StrCat("no part with key ", number));
  Reader r(stmt);
  return ReadSummary(r);
}

// --- SqliteStore ---

SqliteStore::SqliteStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SqliteStore::~SqliteStore() = default;

absl::StatusOr<std::unique_ptr<SqliteStore>> SqliteStore::Open(
    const std::string& path, const SqliteStoreOptions& options) {
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (!exists) {
    if (options.read_only || !options.create)
      return absl::NotFoundError(absl::StrCat("store not found: ", path));
  } else {
    ISODEX_RETURN_IF_ERROR(CheckFileHeader(path));
  }
  const int flags =
      options.read_only
          ? SQLITE_OPEN_READONLY
          : SQLITE_OPEN_READWRITE | (options.create ? SQLITE_OPEN_CREATE : 0);
  ISODEX_ASSIGN_OR_RETURN(Database db, Database::Open(path, flags));
  const int busy_rc = sqlite3_busy_timeout(db.get(), options.busy_timeout_ms);
  if (busy_rc != SQLITE_OK)
    return SqliteStatus(busy_rc, db.get(), "busy_timeout");

  // Everything up to the migration only reads.
  ISODEX_ASSIGN_OR_RETURN(int64_t version, db.QueryInt("PRAGMA user_version"));
  ISODEX_ASSIGN_OR_RETURN(int64_t app_id, db.QueryInt("PRAGMA application_id"));
  ISODEX_ASSIGN_OR_RETURN(int64_t objects,
                          db.QueryInt("SELECT count(*) FROM sqlite_master"));
  if (version > kSchemaVersion)
    return absl::FailedPreconditionError(absl::StrCat(
        "store schema version ", version, " is newer than this build reads (",
        kSchemaVersion, "); use a newer isodex: ", path));
  if (version == 0 && objects > 0)
    return absl::FailedPreconditionError(absl::StrCat(
        "SQLite database without an isodex schema, not a store: ", path));
  if (version > 0 && app_id != kApplicationId)
    return absl::FailedPreconditionError(
        absl::StrCat("SQLite database of another application (application_id ",
                     app_id, "), not a store: ", path));
  if (options.verify_on_open) {
    ISODEX_ASSIGN_OR_RETURN(std::string check,
                            db.QueryText("PRAGMA quick_check"));
    if (check != "ok")
      return absl::DataLossError(
          absl::StrCat("store damaged: quick_check: ", check, ": ", path));
  }
  if (options.read_only) {
    if (version < kSchemaVersion)
      return absl::FailedPreconditionError(
          absl::StrCat("store schema version ", version, " needs migrating to ",
                       kSchemaVersion, "; open it once read-write: ", path));
  } else {
    ISODEX_ASSIGN_OR_RETURN(std::string mode,
                            db.QueryText("PRAGMA journal_mode = WAL"));
    if (mode != "wal")
      return absl::UnavailableError(absl::StrCat(
          "store cannot use WAL journal (got '", mode, "'): ", path));
    // WAL keeps the database consistent with NORMAL; a power loss may drop
    // the last commits only.
    ISODEX_RETURN_IF_ERROR(db.Exec("PRAGMA synchronous = NORMAL"));
    if (version < kSchemaVersion) {
      ISODEX_RETURN_IF_ERROR(Migrate(db, SchemaMigrations(), kSchemaVersion));
    }
  }
  ISODEX_RETURN_IF_ERROR(db.Exec("PRAGMA foreign_keys = ON"));
  ISODEX_ASSIGN_OR_RETURN(int64_t foreign_keys,
                          db.QueryInt("PRAGMA foreign_keys"));
  if (foreign_keys != 1)
    return absl::InternalError("sqlite: foreign keys unavailable");
  auto impl = std::make_unique<Impl>(path, options, std::move(db));
  impl->schema_version = kSchemaVersion;
  return std::unique_ptr<SqliteStore>(new SqliteStore(std::move(impl)));
}

absl::Status SqliteStore::Put(const PartRecord& record) {
  ISODEX_RETURN_IF_ERROR(impl_->CheckWritable());
  ISODEX_RETURN_IF_ERROR(ValidateRecord(record));
  return impl_->Note(impl_->PutLocked(record));
}

absl::StatusOr<PartRecord> SqliteStore::Get(const std::string& part_id) {
  auto run = [&]() -> absl::StatusOr<PartRecord> {
    // One read transaction: a consistent snapshot while others write.
    ISODEX_ASSIGN_OR_RETURN(
        Transaction txn,
        Transaction::Begin(impl_->db, Transaction::Mode::kDeferred));
    ISODEX_ASSIGN_OR_RETURN(PartRecord record,
                            ReadPartRows(impl_->db, part_id));
    ISODEX_RETURN_IF_ERROR(txn.Commit());
    return record;
  };
  return impl_->Note(run());
}

absl::StatusOr<PartSummary> SqliteStore::GetSummary(
    const std::string& part_id) {
  return impl_->Note(impl_->SummaryWhere("part_id = ?", &part_id, 0));
}

absl::StatusOr<PartSummary> SqliteStore::GetSummaryByKey(int64_t key) {
  return impl_->Note(impl_->SummaryWhere("id = ?", nullptr, key));
}

absl::Status SqliteStore::Delete(const std::string& part_id) {
  ISODEX_RETURN_IF_ERROR(impl_->CheckWritable());
  auto run = [&]() -> absl::Status {
    Database& db = impl_->db;
    ISODEX_ASSIGN_OR_RETURN(
        Transaction txn, Transaction::Begin(db, Transaction::Mode::kImmediate));
    ISODEX_ASSIGN_OR_RETURN(Statement del,
                            db.Prepare("DELETE FROM parts WHERE part_id = ?"));
    ISODEX_RETURN_IF_ERROR(del.BindText(1, part_id));
    ISODEX_RETURN_IF_ERROR(del.Run());
    if (db.Changes() == 0)
      return absl::NotFoundError(absl::StrCat("no part '", part_id, "'"));
    return txn.Commit();
  };
  return impl_->Note(run());
}

absl::StatusOr<ListPage> SqliteStore::List(const ListOptions& options) {
  if (options.page_size < 1 || options.page_size > kMaxPageSize)
    return absl::InvalidArgumentError(absl::StrCat(
        "page size ", options.page_size, " outside [1, ", kMaxPageSize, "]"));
  std::string after;
  if (!options.page_token.empty()) {
    ISODEX_ASSIGN_OR_RETURN(after, DecodePageToken(options.page_token));
  }
  auto run = [&]() -> absl::StatusOr<ListPage> {
    ISODEX_ASSIGN_OR_RETURN(
        Statement stmt,
        impl_->db.Prepare(absl::StrCat(
            "SELECT ", kSummaryColumns, " FROM parts WHERE part_id > ?",
            options.status ? " AND status = ?" : "", " ORDER BY part_id LIMIT ",
            options.page_size + 1)));
    ISODEX_RETURN_IF_ERROR(stmt.BindText(1, after));
    if (options.status) {
      ISODEX_RETURN_IF_ERROR(stmt.BindText(2, PartStatusName(*options.status)));
    }
    ListPage page;
    while (true) {
      ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
      if (!row) break;
      if (static_cast<int32_t>(page.parts.size()) == options.page_size) {
        page.next_page_token = EncodePageToken(page.parts.back().part_id);
        break;
      }
      Reader r(stmt);
      ISODEX_ASSIGN_OR_RETURN(PartSummary s, ReadSummary(r));
      page.parts.push_back(std::move(s));
    }
    return page;
  };
  return impl_->Note(run());
}

absl::StatusOr<std::vector<std::string>> SqliteStore::FindBySha256(
    const std::string& sha256) {
  auto run = [&]() -> absl::StatusOr<std::vector<std::string>> {
    ISODEX_ASSIGN_OR_RETURN(
        Statement stmt,
        impl_->db.Prepare(
            "SELECT part_id FROM parts WHERE sha256 = ? ORDER BY part_id"));
    ISODEX_RETURN_IF_ERROR(stmt.BindText(1, sha256));
    std::vector<std::string> ids;
    while (true) {
      ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
      if (!row) break;
      ids.push_back(stmt.ColumnText(0));
    }
    return ids;
  };
  return impl_->Note(run());
}

absl::StatusOr<int64_t> SqliteStore::Count(std::optional<PartStatus> status) {
  auto run = [&]() -> absl::StatusOr<int64_t> {
    ISODEX_ASSIGN_OR_RETURN(
        Statement stmt,
        impl_->db.Prepare(status ? "SELECT count(*) FROM parts WHERE status = ?"
                                 : "SELECT count(*) FROM parts"));
    if (status) {
      ISODEX_RETURN_IF_ERROR(stmt.BindText(1, PartStatusName(*status)));
    }
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
    if (!row) return absl::InternalError("sqlite: count returned no row");
    return stmt.ColumnInt(0);
  };
  return impl_->Note(run());
}

absl::StatusOr<int64_t> SqliteStore::ChangeCounter() {
  auto run = [&]() -> absl::StatusOr<int64_t> {
    ISODEX_ASSIGN_OR_RETURN(Statement stmt, impl_->db.Prepare("PRAGMA data_version"));
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
    if (!row) return absl::InternalError("sqlite: data_version returned no row");
    return stmt.ColumnInt(0);
  };
  return impl_->Note(run());
}

absl::StatusOr<int32_t> SqliteStore::VectorDims(VectorKind kind) {
  switch (kind) {
    case VectorKind::kSignature:
      return kSignatureDims;
    case VectorKind::kGlobalDescriptor:
      return impl_->Note(impl_->DescriptorDims("global_dims", ""));
    case VectorKind::kFaceDescriptor:
      return impl_->Note(impl_->DescriptorDims("face_descriptor_dims", ""));
  }
  return absl::InvalidArgumentError("unknown vector kind");
}

absl::StatusOr<std::vector<ChunkStamp>> SqliteStore::ListVectorChunks(
    VectorKind kind) {
  std::string_view sql;
  switch (kind) {
    case VectorKind::kSignature:
      sql =
          "SELECT id, signature_hash, signature_rows FROM parts WHERE "
          "signature_rows > 0 ORDER BY id";
      break;
    case VectorKind::kGlobalDescriptor:
      sql =
          "SELECT id, global_hash, 1 FROM parts WHERE global_dims > 0 "
          "ORDER BY id";
      break;
    case VectorKind::kFaceDescriptor:
      sql =
          "SELECT id, face_descriptor_hash, face_descriptor_rows FROM parts "
          "WHERE face_descriptor_rows > 0 ORDER BY id";
      break;
  }
  auto run = [&]() -> absl::StatusOr<std::vector<ChunkStamp>> {
    ISODEX_ASSIGN_OR_RETURN(Statement stmt, impl_->db.Prepare(sql));
    std::vector<ChunkStamp> stamps;
    while (true) {
      ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
      if (!row) break;
      stamps.push_back(
          {stmt.ColumnInt(0), IntToHash(stmt.ColumnInt(1)), stmt.ColumnInt(2)});
    }
    return stamps;
  };
  return impl_->Note(run());
}

absl::StatusOr<VectorChunk> SqliteStore::ReadVectorChunk(VectorKind kind,
                                                         int64_t key) {
  auto run = [&]() -> absl::StatusOr<VectorChunk> {
    ISODEX_ASSIGN_OR_RETURN(
        Transaction txn,
        Transaction::Begin(impl_->db, Transaction::Mode::kDeferred));
    ISODEX_ASSIGN_OR_RETURN(VectorChunk chunk,
                            ReadChunkRows(impl_->db, kind, key));
    ISODEX_RETURN_IF_ERROR(txn.Commit());
    return chunk;
  };
  return impl_->Note(run());
}

absl::Status SqliteStore::CheckIntegrity() {
  auto run = [&]() -> absl::Status {
    std::vector<std::string> problems;
    {
      ISODEX_ASSIGN_OR_RETURN(Statement stmt,
                              impl_->db.Prepare("PRAGMA integrity_check(20)"));
      while (true) {
        ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
        if (!row) break;
        const std::string line = stmt.ColumnText(0);
        if (line != "ok") problems.push_back(line);
      }
    }
    // Foreign keys cannot be checked reliably in a damaged file.
    if (!problems.empty())
      return absl::DataLossError(absl::StrJoin(problems, "; "));
    {
      ISODEX_ASSIGN_OR_RETURN(Statement stmt,
                              impl_->db.Prepare("PRAGMA foreign_key_check"));
      while (true) {
        ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
        if (!row) break;
        if (problems.size() < 20)
          problems.push_back(absl::StrCat("foreign key violation in ",
                                          stmt.ColumnText(0), " row ",
                                          stmt.ColumnInt(1)));
      }
    }
    if (problems.empty()) return absl::OkStatus();
    return absl::DataLossError(absl::StrJoin(problems, "; "));
  };
  return impl_->Note(run());
}

absl::Status SqliteStore::Vacuum() {
  ISODEX_RETURN_IF_ERROR(impl_->CheckWritable());
  absl::Status s = impl_->db.Exec("VACUUM");
  if (s.ok()) s = impl_->db.Exec("PRAGMA wal_checkpoint(TRUNCATE)");
  return impl_->Note(s);
}

const std::string& SqliteStore::path() const { return impl_->path; }
int32_t SqliteStore::schema_version() const { return impl_->schema_version; }

}  // namespace isodex
