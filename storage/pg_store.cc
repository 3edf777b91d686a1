#include "storage/pg_store.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "storage/part_rows.h"
#include "storage/pg_db.h"
#include "storage/pg_schema.h"
#include "storage/store_queries.h"

namespace isodex {

struct PgStore::Impl {
  std::string name;  // the redacted URI
  PgStoreOptions options;
  std::unique_ptr<PgConnection> conn;
  int64_t own_changes = 0;  // committed through this object
  bool damaged = false;

  // Errors name the database; DataLoss also refuses later writes.
  absl::Status Note(absl::Status s) {
    if (s.ok()) return s;
    if (s.code() == absl::StatusCode::kDataLoss) {
      damaged = true;
      return absl::DataLossError(absl::StrCat("store damaged: ", name, ": ", s.message()));
    }
    if (s.code() == absl::StatusCode::kNotFound || s.code() == absl::StatusCode::kInvalidArgument)
      return s;  // about the request, not the database
    return absl::Status(s.code(), absl::StrCat(name, ": ", s.message()));
  }
  template <typename T>
  absl::StatusOr<T> Note(absl::StatusOr<T> s) {
    if (s.ok()) return s;
    return Note(s.status());
  }

  absl::Status CheckWritable() const {
    if (options.read_only)
      return absl::FailedPreconditionError(absl::StrCat("store opened read-only: ", name));
    if (damaged)
      return absl::FailedPreconditionError(
          absl::StrCat("store refuses writes after finding damage: ", name));
    return absl::OkStatus();
  }

  // Takes the writers' lock (the counter row) first, runs `body`, commits.
  template <typename Body>
  absl::Status Write(Body&& body) {
    ISODEX_ASSIGN_OR_RETURN(PgTransaction txn, PgTransaction::Begin(*conn));
    PgStatement bump(conn.get(), "UPDATE store_state SET changes = changes + 1 WHERE id = 1");
    ISODEX_RETURN_IF_ERROR(bump.Run());
    if (conn->Changes() != 1) return absl::DataLossError("store_state has no counter row");
    ISODEX_RETURN_IF_ERROR(body());
    ISODEX_RETURN_IF_ERROR(txn.Commit());
    ++own_changes;
    return absl::OkStatus();
  }

  // Runs `body` in one read-only snapshot.
  template <typename T, typename Body>
  absl::StatusOr<T> Snapshot(Body&& body) {
    ISODEX_ASSIGN_OR_RETURN(
        PgTransaction txn,
        PgTransaction::Begin(*conn, "ISOLATION LEVEL REPEATABLE READ READ ONLY"));
    ISODEX_ASSIGN_OR_RETURN(T value, body());
    ISODEX_RETURN_IF_ERROR(txn.Commit());
    return value;
  }
};

PgStore::PgStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PgStore::~PgStore() = default;

absl::StatusOr<std::unique_ptr<PgStore>> PgStore::Open(const std::string& uri,
                                                       const PgStoreOptions& options) {
  const std::string name = RedactPgUri(uri);
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PgConnection> conn, PgConnection::Open(uri));
  auto named = [&](absl::Status s) {
    return absl::Status(s.code(), absl::StrCat(s.message(), ": ", name));
  };
  absl::StatusOr<int> version = PgSchemaVersion(*conn);
  if (!version.ok()) return named(version.status());
  if (*version > kPgSchemaVersion)
    return named(absl::FailedPreconditionError(
        absl::StrCat("store schema version ", *version, " is newer than this build reads (",
                     kPgSchemaVersion, "); use a newer isodex")));
  if (options.read_only || !options.create) {
    if (*version == 0) return named(absl::NotFoundError("no isodex store in this database"));
  }
  if (options.read_only) {
    if (*version < kPgSchemaVersion)
      return named(absl::FailedPreconditionError(
          absl::StrCat("store schema version ", *version, " needs migrating to ",
                       kPgSchemaVersion,
                       "; a command that writes to it migrates it (isodex index, or isodex "
                       "compact, which also rewrites its parts compactly)")));
    if (absl::Status s = conn->Exec("SET default_transaction_read_only = on"); !s.ok())
      return named(s);
  } else if (*version < kPgSchemaVersion) {
    if (absl::Status s = MigratePg(*conn); !s.ok()) return named(s);
  }
  auto impl = std::make_unique<Impl>();
  impl->name = name;
  impl->options = options;
  impl->conn = std::move(conn);
  return std::unique_ptr<PgStore>(new PgStore(std::move(impl)));
}

absl::Status PgStore::Put(const PartRecord& record) {
  ISODEX_RETURN_IF_ERROR(impl_->CheckWritable());
  ISODEX_RETURN_IF_ERROR(ValidateRecord(record));
  PgConnection& db = *impl_->conn;
  return impl_->Note(impl_->Write([&]() -> absl::Status {
    ISODEX_RETURN_IF_ERROR(CheckDescriptorDims(db, record));
    PgStatement del(&db, "DELETE FROM parts WHERE part_id = ?");
    ISODEX_RETURN_IF_ERROR(del.BindText(1, record.part_id));
    ISODEX_RETURN_IF_ERROR(del.Run());
    int64_t key = 0;
    return InsertPartRows(db, record, &key);
  }));
}

absl::StatusOr<PartRecord> PgStore::Get(const std::string& part_id) {
  return impl_->Note(impl_->Snapshot<PartRecord>(
      [&]() { return ReadPartRows(*impl_->conn, part_id); }));
}

absl::StatusOr<PartSummary> PgStore::GetSummary(const std::string& part_id) {
  return impl_->Note(ReadSummaryWhere(*impl_->conn, "part_id = ?", &part_id, 0));
}

absl::StatusOr<PartSummary> PgStore::GetSummaryByKey(int64_t key) {
  return impl_->Note(ReadSummaryWhere(*impl_->conn, "id = ?", nullptr, key));
}

absl::Status PgStore::Delete(const std::string& part_id) {
  ISODEX_RETURN_IF_ERROR(impl_->CheckWritable());
  PgConnection& db = *impl_->conn;
  return impl_->Note(impl_->Write([&]() -> absl::Status {
    PgStatement del(&db, "DELETE FROM parts WHERE part_id = ?");
    ISODEX_RETURN_IF_ERROR(del.BindText(1, part_id));
    ISODEX_RETURN_IF_ERROR(del.Run());
    if (db.Changes() == 0) return absl::NotFoundError(absl::StrCat("no part '", part_id, "'"));
    return absl::OkStatus();
  }));
}

absl::StatusOr<ListPage> PgStore::List(const ListOptions& options) {
  return impl_->Note(ListParts(*impl_->conn, options));
}

absl::StatusOr<std::vector<std::string>> PgStore::FindBySha256(const std::string& sha256) {
  return impl_->Note(FindPartsBySha256(*impl_->conn, sha256));
}

absl::StatusOr<int64_t> PgStore::Count(std::optional<PartStatus> status) {
  return impl_->Note(CountParts(*impl_->conn, status));
}

absl::StatusOr<int64_t> PgStore::ChangeCounter() {
  auto run = [&]() -> absl::StatusOr<int64_t> {
    PgStatement stmt(impl_->conn.get(), "SELECT changes FROM store_state WHERE id = 1");
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
    if (!row) return absl::DataLossError("store_state has no counter row");
    return stmt.ColumnInt(0) - impl_->own_changes;
  };
  return impl_->Note(run());
}

absl::StatusOr<int32_t> PgStore::VectorDims(VectorKind kind) {
  return impl_->Note(StoredVectorDims(*impl_->conn, kind));
}

absl::StatusOr<std::vector<ChunkStamp>> PgStore::ListVectorChunks(VectorKind kind) {
  return impl_->Note(ListChunkStamps(*impl_->conn, kind));
}

absl::StatusOr<VectorChunk> PgStore::ReadVectorChunk(VectorKind kind, int64_t key) {
  return impl_->Note(impl_->Snapshot<VectorChunk>(
      [&]() { return ReadChunkRows(*impl_->conn, kind, key); }));
}

absl::StatusOr<std::vector<VectorChunk>> PgStore::ReadVectorChunks(
    VectorKind kind, const std::vector<int64_t>& keys) {
  return impl_->Note(impl_->Snapshot<std::vector<VectorChunk>>(
      [&]() -> absl::StatusOr<std::vector<VectorChunk>> {
        std::vector<VectorChunk> chunks;
        chunks.reserve(keys.size());
        for (int64_t key : keys) {
          absl::StatusOr<VectorChunk> chunk = ReadChunkRows(*impl_->conn, kind, key);
          if (absl::IsNotFound(chunk.status())) continue;
          if (!chunk.ok()) return chunk.status();
          chunks.push_back(*std::move(chunk));
        }
        return chunks;
      }));
}

absl::Status PgStore::Vacuum() {
  ISODEX_RETURN_IF_ERROR(impl_->CheckWritable());
  return impl_->Note(impl_->conn->Exec("VACUUM ANALYZE"));
}

const std::string& PgStore::name() const { return impl_->name; }
PgConnection& PgStore::connection() { return *impl_->conn; }

}  // namespace isodex
