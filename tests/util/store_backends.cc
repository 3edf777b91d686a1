#include "tests/util/store_backends.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <regex>

#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "storage/pg_db.h"
#include "storage/sqlite_db.h"

namespace isodex::testing {
namespace {

constexpr char kUriFile[] = ISODEX_BINARY_DIR "/pgtest/uri";

absl::StatusOr<int64_t> PgExec(const std::string& uri, const std::string& sql) {
  absl::StatusOr<std::unique_ptr<PgConnection>> conn = PgConnection::Open(uri);
  if (!conn.ok()) return conn.status();
  PgStatement stmt(conn->get(), sql);
  if (absl::Status s = stmt.Run(); !s.ok()) return s;
  return (*conn)->Changes();
}

absl::StatusOr<int64_t> PgQueryInt(const std::string& uri, const std::string& sql) {
  absl::StatusOr<std::unique_ptr<PgConnection>> conn = PgConnection::Open(uri);
  if (!conn.ok()) return conn.status();
  PgStatement stmt(conn->get(), sql);
  absl::StatusOr<bool> row = stmt.Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::NotFoundError("no row: " + sql);
  return stmt.ColumnInt(0);
}

}  // namespace

std::string BackendName(StoreBackend backend) {
  return backend == StoreBackend::kSqlite ? "Sqlite" : "Postgres";
}

absl::StatusOr<std::string> TestClusterUri() {
  std::ifstream in(kUriFile);
  std::string uri;
  if (!in || !std::getline(in, uri) || uri.empty())
    return absl::FailedPreconditionError(absl::StrCat(
        "no PostgreSQL test cluster (", kUriFile,
        " missing): run the tests through ctest, whose fixture pg_cluster starts it, or "
        "scripts/pg-test-cluster start <build>/pgtest"));
  return std::string(absl::StripAsciiWhitespace(uri));
}

ScratchStore::ScratchStore(StoreBackend backend, const std::string& tag)
    : backend_(backend), dir_(tag) {
  if (backend == StoreBackend::kSqlite) {
    db_ = dir_ / "parts.db";
    return;
  }
  absl::StatusOr<std::string> base = TestClusterUri();
  if (!base.ok()) {
    status_ = base.status();
    return;
  }
  static std::atomic<int> next{0};
  schema_ = absl::StrCat("t_", getpid(), "_", next++);
  absl::StatusOr<int64_t> made = PgExec(*base, "CREATE SCHEMA " + schema_);
  if (!made.ok()) {
    status_ = made.status();
    return;
  }
  db_ = absl::StrCat(*base, "&options=-csearch_path%3D", schema_);
}

ScratchStore::~ScratchStore() {
  if (!schema_.empty() && status_.ok()) (void)Exec("DROP SCHEMA " + schema_ + " CASCADE");
}

absl::Status ScratchStore::WithConnection(
    const std::function<absl::Status(SqlConnection&)>& fn) {
  if (!status_.ok()) return status_;
  if (backend_ == StoreBackend::kPostgres) {
    absl::StatusOr<std::unique_ptr<PgConnection>> conn = PgConnection::Open(db_);
    if (!conn.ok()) return conn.status();
    return fn(**conn);
  }
  absl::StatusOr<Database> db = Database::Open(db_, SQLITE_OPEN_READWRITE);
  if (!db.ok()) return db.status();
  return fn(*db);
}

absl::StatusOr<int64_t> ScratchStore::Exec(const std::string& sql) {
  if (!status_.ok()) return status_;
  if (backend_ == StoreBackend::kPostgres) {
    static const std::regex kBlob("X'([0-9A-Fa-f]*)'");
    return PgExec(db_, std::regex_replace(sql, kBlob, "'\\x$1'::bytea"));
  }
  absl::StatusOr<Database> db = Database::Open(db_, SQLITE_OPEN_READWRITE);
  if (!db.ok()) return db.status();
  if (absl::Status s = db->Exec(sql); !s.ok()) return s;
  return db->Changes();
}

}  // namespace isodex::testing

namespace isodex::testing {

absl::StatusOr<int64_t> ScratchStore::QueryInt(const std::string& sql) {
  if (!status_.ok()) return status_;
  if (backend_ == StoreBackend::kPostgres) return PgQueryInt(db_, sql);
  absl::StatusOr<Database> db = Database::Open(db_, SQLITE_OPEN_READONLY);
  if (!db.ok()) return db.status();
  return db->QueryInt(sql);
}

}  // namespace isodex::testing
