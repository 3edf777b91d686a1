#include "storage/pg_db.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <regex>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/strip.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// Type oids of pg_type (stable across releases).
constexpr Oid kBoolOid = 16, kByteaOid = 17, kInt8Oid = 20, kInt2Oid = 21,
              kInt4Oid = 23, kTextOid = 25, kFloat4Oid = 700,
              kFloat8Oid = 701, kBpcharOid = 1042, kVarcharOid = 1043;

uint64_t ReadBigEndian(const char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

std::string BigEndian64(uint64_t v) {
  std::string out(8, '\0');
  for (int i = 7; i >= 0; --i, v >>= 8) out[i] = static_cast<char>(v & 0xff);
  return out;
}

// `?` -> `$n` outside quoted literals and identifiers.
std::string NumberPlaceholders(std::string_view sql, int* count) {
  std::string out;
  char quote = 0;
  for (char c : sql) {
    if (quote != 0) {
      if (c == quote) quote = 0;
      out.push_back(c);
    } else if (c == '\'' || c == '"') {
      quote = c;
      out.push_back(c);
    } else if (c == '?') {
      absl::StrAppend(&out, "$", ++*count);
    } else {
      out.push_back(c);
    }
  }
  return out;
}

absl::Status ConnectError(const std::string& uri, std::string message) {
  absl::StripTrailingAsciiWhitespace(&message);
  message = absl::StrReplaceAll(message, {{"\n\t", " "}, {"\n", " "}});
  const std::string text =
      absl::StrCat("postgresql: cannot connect to ", RedactPgUri(uri), ": ", message);
  if (absl::StrContains(message, "database \"") && absl::StrContains(message, "does not exist"))
    return absl::NotFoundError(text);
  if (absl::StrContains(message, "authentication failed") ||
      absl::StrContains(message, "pg_hba.conf") || absl::StrContains(message, "role \"") ||
      absl::StrContains(message, "permission denied"))
    return absl::PermissionDeniedError(text);
  return absl::UnavailableError(text);
}

void IgnoreNotice(void*, const char*) {}

}  // namespace

std::string RedactPgUri(const std::string& uri) {
  static const std::regex kUserInfo(R"(^([a-z]+://[^:/@?]*):[^@/?]*@)");
  static const std::regex kPasswordKey(R"((password\s*=\s*)('[^']*'|[^&\s]*))");
  std::string out = std::regex_replace(uri, kUserInfo, "$1:***@");
  return std::regex_replace(out, kPasswordKey, "$1***");
}

absl::Status PgStatus(const PGresult* result, PGconn* conn, std::string_view context) {
  std::string message = result != nullptr ? PQresultErrorMessage(result) : "";
  if (message.empty() && conn != nullptr) message = PQerrorMessage(conn);
  absl::StripTrailingAsciiWhitespace(&message);
  const char* state = result != nullptr ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  const std::string code = state != nullptr ? state : "";
  const std::string text = absl::StrCat("postgresql: ", Sv(context), ": ", message,
                                        code.empty() ? "" : absl::StrCat(" (SQLSTATE ", code, ")"));
  if (code.empty()) return absl::UnavailableError(text);  // no answer: connection lost
  const std::string cls = code.substr(0, 2);
  if (cls == "23" || cls == "22") return absl::InvalidArgumentError(text);
  if (cls == "08" || cls == "57" || cls == "40" || code == "55P03")
    return absl::UnavailableError(text);
  if (cls == "28" || code == "42501") return absl::PermissionDeniedError(text);
  if (code == "3D000") return absl::NotFoundError(text);
  if (code == "25006") return absl::FailedPreconditionError(text);
  if (cls == "53") return absl::ResourceExhaustedError(text);
  if (code == "XX001" || code == "XX002") return absl::DataLossError(text);
  return absl::InternalError(text);
}

// --- PgConnection ---

absl::StatusOr<std::unique_ptr<PgConnection>> PgConnection::Open(const std::string& uri) {
  char* parse_error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(uri.c_str(), &parse_error);
  if (parsed == nullptr) {
    std::string message = parse_error != nullptr ? parse_error : "out of memory";
    PQfreemem(parse_error);
    absl::StripTrailingAsciiWhitespace(&message);
    return absl::InvalidArgumentError(
        absl::StrCat("postgresql: bad connection URI ", RedactPgUri(uri), ": ", message));
  }
  PQconninfoFree(parsed);
  // Defaults first: the URI's own values override them.
  const char* keys[] = {"connect_timeout", "fallback_application_name", "dbname", nullptr};
  const char* values[] = {"10", "isodex", uri.c_str(), nullptr};
  PGconn* conn = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (conn == nullptr) return absl::ResourceExhaustedError("postgresql: out of memory");
  if (PQstatus(conn) != CONNECTION_OK) {
    absl::Status s = ConnectError(uri, PQerrorMessage(conn));
    PQfinish(conn);
    return s;
  }
  PQsetNoticeProcessor(conn, IgnoreNotice, nullptr);
  std::unique_ptr<PgConnection> c(new PgConnection(conn));
  ISODEX_RETURN_IF_ERROR(c->Exec("SET client_encoding = 'UTF8'"));
  return c;
}

PgConnection::~PgConnection() {
  if (conn_ != nullptr) PQfinish(conn_);
}

absl::Status PgConnection::Exec(std::string_view sql) {
  const std::string text(sql);
  PGresult* r = PQexec(conn_, text.c_str());
  const ExecStatusType st = PQresultStatus(r);
  absl::Status s = (st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK)
                       ? absl::OkStatus()
                       : PgStatus(r, conn_, text.substr(0, 80));
  PQclear(r);
  return s;
}

absl::StatusOr<std::unique_ptr<SqlStatement>> PgConnection::PrepareRows(std::string_view sql) {
  return std::unique_ptr<SqlStatement>(new PgStatement(this, sql));
}

// --- PgStatement ---

PgStatement::PgStatement(PgConnection* conn, std::string_view sql) : conn_(conn) {
  int count = 0;
  sql_ = NumberPlaceholders(sql, &count);
  types_.assign(count, 0);
  values_.resize(count);
}

PgStatement::~PgStatement() { PQclear(result_); }

absl::Status PgStatement::Bind(int index, Oid type, std::optional<std::string> value) {
  if (index < 1 || index > parameter_count())
    return absl::InvalidArgumentError(
        absl::StrCat("postgresql: parameter ", index, " outside [1, ", parameter_count(),
                     "] of: ", sql_.substr(0, 80)));
  types_[index - 1] = type;
  values_[index - 1] = std::move(value);
  return absl::OkStatus();
}

absl::Status PgStatement::BindInt(int index, int64_t value) {
  return Bind(index, kInt8Oid, BigEndian64(static_cast<uint64_t>(value)));
}
absl::Status PgStatement::BindDouble(int index, double value) {
  uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return Bind(index, kFloat8Oid, BigEndian64(bits));
}
absl::Status PgStatement::BindText(int index, std::string_view value) {
  return Bind(index, kTextOid, std::string(value));
}
absl::Status PgStatement::BindBlob(int index, std::string_view value) {
  return Bind(index, kByteaOid, std::string(value));
}
absl::Status PgStatement::BindNull(int index) { return Bind(index, 0, std::nullopt); }

absl::Status PgStatement::Execute() {
  const int n = parameter_count();
  std::vector<const char*> values(n);
  std::vector<int> lengths(n), formats(n, 1);
  for (int i = 0; i < n; ++i) {
    if (!values_[i]) continue;
    values[i] = values_[i]->data();
    lengths[i] = static_cast<int>(values_[i]->size());
  }
  PQclear(result_);
  result_ = PQexecParams(conn_->get(), sql_.c_str(), n, types_.data(), values.data(),
                         lengths.data(), formats.data(), /*resultFormat=*/1);
  row_ = -1;
  const ExecStatusType st = PQresultStatus(result_);
  if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) {
    absl::Status s = PgStatus(result_, conn_->get(), sql_.substr(0, 80));
    PQclear(result_);
    result_ = nullptr;
    return s;
  }
  conn_->set_changes(std::atoll(PQcmdTuples(result_)));
  return absl::OkStatus();
}

absl::StatusOr<bool> PgStatement::Step() {
  if (result_ == nullptr) ISODEX_RETURN_IF_ERROR(Execute());
  if (row_ + 1 >= PQntuples(result_)) {
    row_ = PQntuples(result_);
    return false;
  }
  ++row_;
  return true;
}

absl::Status PgStatement::Run() {
  ISODEX_RETURN_IF_ERROR(Execute());
  if (PQntuples(result_) != 0)
    return absl::InternalError(
        absl::StrCat("postgresql: statement returned rows: ", sql_.substr(0, 80)));
  return absl::OkStatus();
}

absl::Status PgStatement::Reset() {
  PQclear(result_);
  result_ = nullptr;
  row_ = -1;
  types_.assign(types_.size(), 0);
  values_.assign(values_.size(), std::nullopt);
  return absl::OkStatus();
}

bool PgStatement::ColumnIsNull(int column) const {
  if (result_ == nullptr || row_ < 0 || row_ >= PQntuples(result_) || column < 0 ||
      column >= PQnfields(result_))
    return true;
  return PQgetisnull(result_, row_, column) != 0;
}

int64_t PgStatement::ColumnInt(int column) const {
  if (ColumnIsNull(column)) return 0;
  const char* p = PQgetvalue(result_, row_, column);
  const int len = PQgetlength(result_, row_, column);
  switch (PQftype(result_, column)) {
    case kInt8Oid:
      return len == 8 ? static_cast<int64_t>(ReadBigEndian(p, 8)) : 0;
    case kInt4Oid:
      return len == 4 ? static_cast<int32_t>(ReadBigEndian(p, 4)) : 0;
    case kInt2Oid:
      return len == 2 ? static_cast<int16_t>(ReadBigEndian(p, 2)) : 0;
    case kBoolOid:
      return len == 1 && p[0] != 0 ? 1 : 0;
    default:
      return 0;
  }
}

double PgStatement::ColumnDouble(int column) const {
  if (ColumnIsNull(column)) return std::nan("");
  const char* p = PQgetvalue(result_, row_, column);
  const int len = PQgetlength(result_, row_, column);
  switch (PQftype(result_, column)) {
    case kFloat8Oid: {
      if (len != 8) return std::nan("");
      const uint64_t bits = ReadBigEndian(p, 8);
      double v;
      std::memcpy(&v, &bits, sizeof v);
      return v;
    }
    case kFloat4Oid: {
      if (len != 4) return std::nan("");
      const uint32_t bits = static_cast<uint32_t>(ReadBigEndian(p, 4));
      float v;
      std::memcpy(&v, &bits, sizeof v);
      return v;
    }
    default:
      return static_cast<double>(ColumnInt(column));
  }
}

std::string PgStatement::ColumnText(int column) const { return std::string(ColumnBlob(column)); }

std::string_view PgStatement::ColumnBlob(int column) const {
  if (ColumnIsNull(column)) return {};
  switch (PQftype(result_, column)) {
    case kTextOid:
    case kVarcharOid:
    case kBpcharOid:
    case kByteaOid:
      return std::string_view(PQgetvalue(result_, row_, column),
                              PQgetlength(result_, row_, column));
    default:
      return {};
  }
}

// --- PgTransaction ---

absl::StatusOr<PgTransaction> PgTransaction::Begin(PgConnection& conn, std::string_view mode) {
  ISODEX_RETURN_IF_ERROR(conn.Exec(absl::StrCat("BEGIN ", Sv(mode))));
  return PgTransaction(&conn);
}

PgTransaction::PgTransaction(PgTransaction&& other) noexcept
    : conn_(std::exchange(other.conn_, nullptr)) {}

PgTransaction::~PgTransaction() {
  if (conn_ != nullptr) (void)conn_->Exec("ROLLBACK");
}

absl::Status PgTransaction::Commit() {
  PgConnection* conn = std::exchange(conn_, nullptr);
  return conn->Exec("COMMIT");
}

}  // namespace isodex
