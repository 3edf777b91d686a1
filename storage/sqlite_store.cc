#include "storage/sqlite_store.h"

#include <sqlite3.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "storage/migrations.h"
#include "storage/part_rows.h"
#include "storage/sqlite_db.h"
#include "storage/store_queries.h"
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

  absl::Status PutLocked(const PartRecord& record);
};

// --- Put ---

absl::Status SqliteStore::Impl::PutLocked(const PartRecord& record) {
  ISODEX_ASSIGN_OR_RETURN(
      Transaction txn, Transaction::Begin(db, Transaction::Mode::kImmediate));
  ISODEX_RETURN_IF_ERROR(CheckDescriptorDims(db, record));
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
                       kSchemaVersion, "; a command that writes to it migrates it (isodex index, or isodex "
                       "compact, which also rewrites its parts compactly): ", path));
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
  return impl_->Note(ReadSummaryWhere(impl_->db, "part_id = ?", &part_id, 0));
}

absl::StatusOr<PartSummary> SqliteStore::GetSummaryByKey(int64_t key) {
  return impl_->Note(ReadSummaryWhere(impl_->db, "id = ?", nullptr, key));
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
  return impl_->Note(ListParts(impl_->db, options));
}

absl::StatusOr<std::vector<std::string>> SqliteStore::FindBySha256(
    const std::string& sha256) {
  return impl_->Note(FindPartsBySha256(impl_->db, sha256));
}

absl::StatusOr<int64_t> SqliteStore::Count(std::optional<PartStatus> status) {
  return impl_->Note(CountParts(impl_->db, status));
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
  return impl_->Note(StoredVectorDims(impl_->db, kind));
}

absl::StatusOr<std::vector<ChunkStamp>> SqliteStore::ListVectorChunks(
    VectorKind kind) {
  return impl_->Note(ListChunkStamps(impl_->db, kind));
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
