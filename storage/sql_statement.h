// The prepared statement and connection that the shared row code
// (part_rows.cc) runs on, implemented by the SQLite wrappers (sqlite_db.h)
// and the libpq ones (pg_db.h). Internal to storage/. SQL is written with
// `?` placeholders; the PostgreSQL statement numbers them `$1, $2, ...`.
#ifndef ISODEX_STORAGE_SQL_STATEMENT_H_
#define ISODEX_STORAGE_SQL_STATEMENT_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace isodex {

class SqlStatement {
 public:
  virtual ~SqlStatement() = default;

  // Parameters are 1-based; values are copied.
  virtual absl::Status BindInt(int index, int64_t value) = 0;
  virtual absl::Status BindDouble(int index, double value) = 0;
  virtual absl::Status BindText(int index, std::string_view value) = 0;
  virtual absl::Status BindBlob(int index, std::string_view value) = 0;
  virtual absl::Status BindNull(int index) = 0;

  // Steps once: true when a row is available, false when done.
  virtual absl::StatusOr<bool> Step() = 0;
  // Runs a statement that must return no row.
  virtual absl::Status Run() = 0;
  // Resets for re-execution and clears the bindings.
  virtual absl::Status Reset() = 0;

  // Columns of the current row, 0-based. A NULL reads as 0, NaN, "" or
  // an empty blob.
  virtual int64_t ColumnInt(int column) const = 0;
  virtual double ColumnDouble(int column) const = 0;
  virtual std::string ColumnText(int column) const = 0;
  // A view valid until the next Step/Reset.
  virtual std::string_view ColumnBlob(int column) const = 0;
  virtual bool ColumnIsNull(int column) const = 0;
};

class SqlConnection {
 public:
  virtual ~SqlConnection() = default;
  virtual absl::StatusOr<std::unique_ptr<SqlStatement>> PrepareRows(
      std::string_view sql) = 0;
};

}  // namespace isodex

#endif  // ISODEX_STORAGE_SQL_STATEMENT_H_
