// RAII wrappers over libpq: a connection and a parameterised statement
// (PQexecParams, binary parameters and results). Internal to storage/ (it
// exposes libpq types); every failure becomes an absl::Status with the
// context, the server's message and its SQLSTATE (PgStatus).
#ifndef ISODEX_STORAGE_PG_DB_H_
#define ISODEX_STORAGE_PG_DB_H_

#include <libpq-fe.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/sql_statement.h"

namespace isodex {

// The URI with its password (user:password@ or password=...) replaced by
// "***": what error messages and logs name.
std::string RedactPgUri(const std::string& uri);

// Maps a failed result to a status by its SQLSTATE class: 23 (integrity),
// 22 (data) -> InvalidArgument; 08 (connection), 57 (shutdown), 40
// (serialization, deadlock), 55P03 (lock not available) -> Unavailable;
// 28 (authorization) -> PermissionDenied; 3D000 (no such database) ->
// NotFound; 25006 (read-only transaction) -> FailedPrecondition; 53
// (resources) -> ResourceExhausted; XX001/XX002 (corruption) -> DataLoss;
// others Internal. The message is "postgresql: <context>: <message>
// (SQLSTATE <code>)".
absl::Status PgStatus(const PGresult* result, PGconn* conn,
                      std::string_view context);

class PgConnection : public SqlConnection {
 public:
  // Connects with `uri` (libpq syntax). Unavailable when the server cannot
  // be reached, PermissionDenied for a refused login, NotFound for a
  // missing database; the message names the redacted URI.
  static absl::StatusOr<std::unique_ptr<PgConnection>> Open(
      const std::string& uri);
  ~PgConnection() override;
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;

  PGconn* get() const { return conn_; }
  // Runs one or more statements without parameters or results (schema
  // SQL, BEGIN/COMMIT). Never used with values that come from input.
  absl::Status Exec(std::string_view sql);
  absl::StatusOr<std::unique_ptr<SqlStatement>> PrepareRows(
      std::string_view sql) override;
  // Rows affected by the last statement run through a PgStatement of this
  // connection (PQcmdTuples).
  int64_t Changes() const { return changes_; }
  void set_changes(int64_t n) { changes_ = n; }

 private:
  explicit PgConnection(PGconn* conn) : conn_(conn) {}
  PGconn* conn_ = nullptr;
  int64_t changes_ = 0;
};

// One statement: `?` placeholders become $1, $2, ...; integers bind as
// int8, doubles as float8, text as text, blobs as bytea, all binary.
// Columns are read in binary: int2/int4/int8/bool for ColumnInt,
// float4/float8 (and integers) for ColumnDouble, text/varchar and bytea
// for ColumnText/ColumnBlob; a column of another type reads as 0/empty.
class PgStatement : public SqlStatement {
 public:
  PgStatement(PgConnection* conn, std::string_view sql);
  ~PgStatement() override;

  absl::Status BindInt(int index, int64_t value) override;
  absl::Status BindDouble(int index, double value) override;
  absl::Status BindText(int index, std::string_view value) override;
  absl::Status BindBlob(int index, std::string_view value) override;
  absl::Status BindNull(int index) override;
  absl::StatusOr<bool> Step() override;
  absl::Status Run() override;
  absl::Status Reset() override;
  int64_t ColumnInt(int column) const override;
  double ColumnDouble(int column) const override;
  std::string ColumnText(int column) const override;
  std::string_view ColumnBlob(int column) const override;
  bool ColumnIsNull(int column) const override;

  // Number of parameters in the SQL.
  int parameter_count() const { return static_cast<int>(types_.size()); }

 private:
  absl::Status Bind(int index, Oid type, std::optional<std::string> value);
  absl::Status Execute();

  PgConnection* conn_;
  std::string sql_;  // with $n placeholders
  std::vector<Oid> types_;
  std::vector<std::optional<std::string>> values_;
  PGresult* result_ = nullptr;
  int row_ = -1;  // the current row of result_
};

// BEGIN ... COMMIT on a connection; rolls back in the destructor unless
// committed.
class PgTransaction {
 public:
  // `isolation`: "" for the default (READ COMMITTED) or e.g.
  // "ISOLATION LEVEL REPEATABLE READ READ ONLY".
  static absl::StatusOr<PgTransaction> Begin(PgConnection& conn,
                                             std::string_view mode = "");
  PgTransaction(PgTransaction&& other) noexcept;
  PgTransaction& operator=(PgTransaction&&) = delete;
  ~PgTransaction();
  absl::Status Commit();

 private:
  explicit PgTransaction(PgConnection* conn) : conn_(conn) {}
  PgConnection* conn_ = nullptr;  // null once committed or rolled back
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_PG_DB_H_
