#include "storage/index_jobs.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "storage/pg_db.h"
#include "storage/pg_schema.h"
#include "storage/sql_rows.h"

namespace isodex {
namespace {

constexpr size_t kRowsPerInsert = 300;

absl::Status InsertJobRows(PgConnection& conn, const std::string& batch,
                           const std::vector<IndexJobRow>& rows) {
  for (size_t first = 0; first < rows.size(); first += kRowsPerInsert) {
    const size_t n = std::min(kRowsPerInsert, rows.size() - first);
    std::string sql = "INSERT INTO index_jobs (batch, part_id, size_hint, state) VALUES ";
    for (size_t i = 0; i < n; ++i) absl::StrAppend(&sql, i ? ", " : "", "(?, ?, ?, 'pending')");
    PgStatement stmt(&conn, sql);
    Binder b(stmt);
    for (size_t i = first; i < first + n; ++i) b.Text(batch).Text(rows[i].part_id).Int(rows[i].size_hint);
    ISODEX_RETURN_IF_ERROR(b.status());
    ISODEX_RETURN_IF_ERROR(stmt.Run());
  }
  return absl::OkStatus();
}

}  // namespace

IndexJobs::IndexJobs(std::unique_ptr<PgConnection> conn, std::string name, std::string owner,
                     double lease_s)
    : conn_(std::move(conn)), name_(std::move(name)), owner_(std::move(owner)), lease_s_(lease_s) {}
IndexJobs::~IndexJobs() = default;

absl::StatusOr<std::unique_ptr<IndexJobs>> IndexJobs::Open(const std::string& uri,
                                                           std::string owner, double lease_s) {
  if (!(lease_s > 0)) return absl::InvalidArgumentError("the lease must be > 0 s");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<PgConnection> conn, PgConnection::Open(uri));
  ISODEX_ASSIGN_OR_RETURN(int version, PgSchemaVersion(*conn));
  if (version < kPgSchemaVersion)
    return absl::FailedPreconditionError(absl::StrCat(
        "store schema version ", version, " has no job table: ", RedactPgUri(uri)));
  return std::unique_ptr<IndexJobs>(
      new IndexJobs(std::move(conn), RedactPgUri(uri), std::move(owner), lease_s));
}

absl::Status IndexJobs::Note(absl::Status s) const {
  if (s.ok()) return s;
  return absl::Status(s.code(), absl::StrCat("index jobs: ", name_, ": ", s.message()));
}

absl::Status IndexJobs::Join(const std::string& batch, const std::vector<IndexJobRow>& rows) {
  for (const IndexJobRow& r : rows)
    if (r.part_id.empty()) return absl::InvalidArgumentError("index jobs: empty part id");
  batch_ = batch;
  auto run = [&]() -> absl::Status {
    ISODEX_ASSIGN_OR_RETURN(PgTransaction txn, PgTransaction::Begin(*conn_));
    // One joining process at a time per batch: the rerun reset below must
    // not hand back jobs that another joiner has just claimed.
    PgStatement lock(conn_.get(), "SELECT pg_advisory_xact_lock(hashtextextended(?, 0))");
    ISODEX_RETURN_IF_ERROR(lock.BindText(1, batch));
    ISODEX_RETURN_IF_ERROR(lock.Step().status());
    PgStatement create(conn_.get(),
                       "INSERT INTO index_batches (batch, jobs) VALUES (?, ?) "
                       "ON CONFLICT (batch) DO NOTHING RETURNING batch");
    Binder b(create);
    b.Text(batch).Int(static_cast<int64_t>(rows.size()));
    ISODEX_RETURN_IF_ERROR(b.status());
    ISODEX_ASSIGN_OR_RETURN(bool created, create.Step());
    if (created) {
      ISODEX_RETURN_IF_ERROR(InsertJobRows(*conn_, batch, rows));
    } else {
      PgStatement reset(conn_.get(),
                        "UPDATE index_jobs SET state = 'pending', owner = '', lease_until = NULL "
                        "WHERE batch = ? AND state = 'done' AND NOT EXISTS (SELECT 1 FROM "
                        "index_jobs WHERE batch = ? AND state <> 'done')");
      ISODEX_RETURN_IF_ERROR(reset.BindText(1, batch));
      ISODEX_RETURN_IF_ERROR(reset.BindText(2, batch));
      ISODEX_RETURN_IF_ERROR(reset.Run());
    }
    return txn.Commit();
  };
  return Note(run());
}

absl::StatusOr<std::vector<std::string>> IndexJobs::Claim(int32_t n) {
  if (n <= 0) return std::vector<std::string>();
  auto run = [&]() -> absl::StatusOr<std::vector<std::string>> {
    PgStatement claim(
        conn_.get(),
        "UPDATE index_jobs j SET state = 'running', owner = ?, "
        "lease_until = now() + make_interval(secs => ?), attempts = j.attempts + 1 "
        "FROM (SELECT part_id FROM index_jobs WHERE batch = ? AND (state = 'pending' OR "
        "(state = 'running' AND lease_until < now())) ORDER BY size_hint DESC, part_id "
        "LIMIT ? FOR UPDATE SKIP LOCKED) c "
        "WHERE j.batch = ? AND j.part_id = c.part_id RETURNING j.part_id");
    Binder b(claim);
    b.Text(owner_).Double(lease_s_).Text(batch_).Int(n).Text(batch_);
    ISODEX_RETURN_IF_ERROR(b.status());
    std::vector<std::string> ids;
    while (true) {
      ISODEX_ASSIGN_OR_RETURN(bool row, claim.Step());
      if (!row) break;
      ids.push_back(claim.ColumnText(0));
    }
    std::sort(ids.begin(), ids.end());
    return ids;
  };
  absl::StatusOr<std::vector<std::string>> ids = run();
  if (!ids.ok()) return Note(ids.status());
  return ids;
}

absl::StatusOr<bool> IndexJobs::Finish(const std::string& part_id, std::string_view outcome) {
  PgStatement finish(conn_.get(),
                     "UPDATE index_jobs SET state = 'done', outcome = ?, lease_until = NULL "
                     "WHERE batch = ? AND part_id = ? AND owner = ? AND state = 'running'");
  Binder b(finish);
  b.Text(outcome).Text(batch_).Text(part_id).Text(owner_);
  if (!b.status().ok()) return Note(b.status());
  if (absl::Status s = finish.Run(); !s.ok()) return Note(s);
  return conn_->Changes() == 1;
}

absl::Status IndexJobs::Heartbeat() {
  PgStatement beat(conn_.get(),
                   "UPDATE index_jobs SET lease_until = now() + make_interval(secs => ?) "
                   "WHERE batch = ? AND owner = ? AND state = 'running'");
  Binder b(beat);
  b.Double(lease_s_).Text(batch_).Text(owner_);
  if (!b.status().ok()) return Note(b.status());
  return Note(beat.Run());
}

absl::StatusOr<IndexBatchState> IndexJobs::State() {
  PgStatement state(
      conn_.get(),
      "SELECT count(*), count(*) FILTER (WHERE state = 'done'), "
      "count(*) FILTER (WHERE state = 'pending'), "
      "count(*) FILTER (WHERE state = 'running' AND lease_until >= now()), "
      "count(*) FILTER (WHERE state = 'running' AND lease_until < now()), "
      "count(DISTINCT owner) FILTER (WHERE state = 'running' AND lease_until >= now()) "
      "FROM index_jobs WHERE batch = ?");
  if (absl::Status s = state.BindText(1, batch_); !s.ok()) return Note(s);
  absl::StatusOr<bool> row = state.Step();
  if (!row.ok()) return Note(row.status());
  if (!*row) return Note(absl::InternalError("no row"));
  IndexBatchState st;
  st.total = state.ColumnInt(0);
  st.done = state.ColumnInt(1);
  st.pending = state.ColumnInt(2);
  st.running = state.ColumnInt(3);
  st.expired = state.ColumnInt(4);
  st.indexers = static_cast<int32_t>(state.ColumnInt(5));
  return st;
}

}  // namespace isodex
