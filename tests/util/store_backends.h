// The two store backends for tests parameterised over them: a SQLite file
// in a scratch folder, or a fresh schema of the test PostgreSQL cluster
// (scripts/pg-test-cluster, started by the ctest fixture pg_cluster; its
// URI in <build>/pgtest/uri). A missing cluster is an error, never a skip.
#ifndef ISODEX_TESTS_UTIL_STORE_BACKENDS_H_
#define ISODEX_TESTS_UTIL_STORE_BACKENDS_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "storage/sql_statement.h"
#include "tests/util/files.h"

namespace isodex::testing {

enum class StoreBackend { kSqlite, kPostgres };
// "Sqlite", "Postgres": test name suffixes.
std::string BackendName(StoreBackend backend);

// The URI of the test cluster's database, or FailedPrecondition saying how
// to start it.
absl::StatusOr<std::string> TestClusterUri();

// One empty store location, removed with the object.
class ScratchStore {
 public:
  explicit ScratchStore(StoreBackend backend, const std::string& tag = "store");
  ~ScratchStore();
  ScratchStore(const ScratchStore&) = delete;
  ScratchStore& operator=(const ScratchStore&) = delete;

  // OK, or why the location could not be made (no cluster).
  const absl::Status& status() const { return status_; }
  StoreBackend backend() const { return backend_; }
  // The --db value: a file path or a connection URI.
  const std::string& db() const { return db_; }
  // A scratch folder beside the store, for other files of the test.
  const std::string& dir() const { return dir_.path(); }

  // Runs `sql` on the store directly (a test's edit; SQLite syntax, whose
  // X'..' blob literals become bytea on PostgreSQL); the rows changed.
  absl::StatusOr<int64_t> Exec(const std::string& sql);
  // Runs `fn` on a connection of its own to the store (a test writing rows
  // the way an older version did); its status.
  absl::Status WithConnection(const std::function<absl::Status(SqlConnection&)>& fn);
  // The integer in the first column of the first row of `sql`.
  absl::StatusOr<int64_t> QueryInt(const std::string& sql);

 private:
  StoreBackend backend_;
  TempDir dir_;
  std::string db_;
  std::string schema_;  // PostgreSQL
  absl::Status status_;
};

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_STORE_BACKENDS_H_
