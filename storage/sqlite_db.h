// RAII wrappers over the sqlite3 C API: a connection, a prepared statement
// and a transaction. Internal to storage/ (it exposes sqlite3 types); every
// SQLite result code becomes an absl::Status with the context and SQLite's
// message (SqliteStatus).
#ifndef ISODEX_STORAGE_SQLITE_DB_H_
#define ISODEX_STORAGE_SQLITE_DB_H_

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/sql_statement.h"

namespace isodex {

// Maps an SQLite result code to a status: CORRUPT -> DataLoss, NOTADB ->
// FailedPrecondition, BUSY/LOCKED -> Unavailable, CONSTRAINT ->
// InvalidArgument, READONLY -> FailedPrecondition, CANTOPEN -> NotFound,
// FULL -> ResourceExhausted, PERM/AUTH -> PermissionDenied, others Internal.
// The message is "sqlite: <context>: <message> (<code name>)".
absl::Status SqliteStatus(int rc, sqlite3* db, std::string_view context);

class Statement;

class Database : public SqlConnection {
 public:
  // Opens `path` with sqlite3_open_v2 `flags`, extended result codes on.
  static absl::StatusOr<Database> Open(const std::string& path, int flags);

  Database(Database&& other) noexcept;
  Database& operator=(Database&& other) noexcept;
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;
  ~Database() override;

  sqlite3* get() const { return db_; }
  // Runs one or more statements without results.
  absl::Status Exec(std::string_view sql);
  absl::StatusOr<Statement> Prepare(std::string_view sql);
  absl::StatusOr<std::unique_ptr<SqlStatement>> PrepareRows(
      std::string_view sql) override;
  // The single integer result of `sql` (e.g. a PRAGMA).
  absl::StatusOr<int64_t> QueryInt(std::string_view sql);
  absl::StatusOr<std::string> QueryText(std::string_view sql);
  int64_t LastInsertRowId() const;
  // Rows changed by the last INSERT/UPDATE/DELETE.
  int64_t Changes() const;

 private:
  explicit Database(sqlite3* db) : db_(db) {}
  sqlite3* db_ = nullptr;
};

class Statement : public SqlStatement {
 public:
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  ~Statement() override;

  // Parameters are 1-based. Text and blobs are copied (SQLITE_TRANSIENT).
  // A NaN double binds as NULL (SQLite stores no NaN); ColumnDouble reads
  // NULL back as NaN.
  absl::Status BindInt(int index, int64_t value) override;
  absl::Status BindDouble(int index, double value) override;
  absl::Status BindText(int index, std::string_view value) override;
  absl::Status BindBlob(int index, std::string_view value) override;
  absl::Status BindNull(int index) override;

  // Steps once: true when a row is available, false when done.
  absl::StatusOr<bool> Step() override;
  // Steps a statement that must return no row.
  absl::Status Run() override;
  // Resets for re-execution and clears the bindings.
  absl::Status Reset() override;

  // Columns are 0-based.
  int64_t ColumnInt(int column) const override;
  double ColumnDouble(int column) const override;
  std::string ColumnText(int column) const override;
  // A view valid until the next Step/Reset.
  std::string_view ColumnBlob(int column) const override;
  bool ColumnIsNull(int column) const override;

 private:
  friend class Database;
  Statement(sqlite3* db, sqlite3_stmt* stmt, std::string_view sql);
  absl::Status Check(int rc, std::string_view what) const;

  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;  // for error messages
};

// BEGIN (IMMEDIATE for writers: takes the write lock up front so that a
// busy database fails at Begin, not at Commit) ... COMMIT; rolls back in
// the destructor unless committed.
class Transaction {
 public:
  enum class Mode { kDeferred, kImmediate };
  static absl::StatusOr<Transaction> Begin(Database& db, Mode mode);

  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  ~Transaction();

  absl::Status Commit();

 private:
  explicit Transaction(Database* db) : db_(db) {}
  Database* db_ = nullptr;  // null once committed or rolled back
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_SQLITE_DB_H_
