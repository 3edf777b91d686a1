// Helpers to bind and read the column groups of the schema
// (docs/schema.md, "Conventions"): Vec3, Box3, IsometryParams and
// RigidTransform spread over several columns, and the summary columns of
// `parts`, for either backend (sql_statement.h). Internal to storage/.
#ifndef ISODEX_STORAGE_SQL_ROWS_H_
#define ISODEX_STORAGE_SQL_ROWS_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/geometry.h"
#include "core/isometry.h"
#include "storage/part_record.h"
#include "storage/sql_statement.h"

namespace isodex {

// Binds consecutive parameters, keeping the first error.
class Binder {
 public:
  explicit Binder(SqlStatement& stmt) : stmt_(stmt) {}
  Binder& Int(int64_t v) { return Keep(stmt_.BindInt(next_++, v)); }
  Binder& Double(double v) { return Keep(stmt_.BindDouble(next_++, v)); }
  Binder& Text(std::string_view v) { return Keep(stmt_.BindText(next_++, v)); }
  Binder& Blob(std::string_view v) { return Keep(stmt_.BindBlob(next_++, v)); }
  Binder& Null() { return Keep(stmt_.BindNull(next_++)); }
  Binder& Vec(const Vec3& v) {
    return Double(v.x()).Double(v.y()).Double(v.z());
  }
  Binder& Box(const Box3& b) { return Vec(b.min).Vec(b.max); }
  Binder& Params(const IsometryParams& p) {
    return Int(static_cast<int>(p.cls))
        .Vec(p.axis_point)
        .Vec(p.axis_direction)
        .Double(p.angle)
        .Vec(p.plane_point)
        .Vec(p.plane_normal)
        .Vec(p.translation);
  }
  Binder& Transform(const RigidTransform& t) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Double(t.rotation(r, c));
    return Vec(t.translation);
  }
  const absl::Status& status() const { return status_; }

 private:
  Binder& Keep(absl::Status s) {
    if (status_.ok() && !s.ok()) status_ = std::move(s);
    return *this;
  }
  SqlStatement& stmt_;
  int next_ = 1;
  absl::Status status_;
};

// Reads consecutive columns of the current row.
class Reader {
 public:
  explicit Reader(const SqlStatement& stmt, int first = 0)
      : stmt_(stmt), next_(first) {}
  int64_t Int() { return stmt_.ColumnInt(next_++); }
  double Double() { return stmt_.ColumnDouble(next_++); }
  std::string Text() { return stmt_.ColumnText(next_++); }
  std::string_view Blob() { return stmt_.ColumnBlob(next_++); }
  bool IsNull() const { return stmt_.ColumnIsNull(next_); }
  void Skip() { ++next_; }
  Vec3 Vec() {
    const double x = Double(), y = Double(), z = Double();
    return Vec3(x, y, z);
  }
  Box3 Box() {
    Box3 b;
    b.min = Vec();
    b.max = Vec();
    return b;
  }
  IsometryParams Params() {
    IsometryParams p;
    p.cls = static_cast<IsometryClass>(Int());
    p.axis_point = Vec();
    p.axis_direction = Vec();
    p.angle = Double();
    p.plane_point = Vec();
    p.plane_normal = Vec();
    p.translation = Vec();
    return p;
  }
  RigidTransform Transform() {
    RigidTransform t;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) t.rotation(r, c) = Double();
    t.translation = Vec();
    return t;
  }

 private:
  const SqlStatement& stmt_;
  int next_;
};

// Column lists that must match the schemas (migrations.cc, pg_schema.cc).
inline constexpr int kParamColumnCount = 17;
inline constexpr absl::string_view kTransformColumns =
    "m_r00, m_r01, m_r02, m_r10, m_r11, m_r12, m_r20, m_r21, m_r22, "
    "m_t_x, m_t_y, m_t_z";
inline constexpr int kTransformColumnCount = 12;
inline constexpr absl::string_view kBoxColumns =
    "bbox_min_x, bbox_min_y, bbox_min_z, bbox_max_x, bbox_max_y, bbox_max_z";

// The summary columns, read by ReadSummary in this order.
inline constexpr absl::string_view kSummaryColumns =
    "id, part_id, source_path, sha256, detector_version, status, error, "
    "indexed_at, format, source_unit, unit_to_mm, bbox_min_x, bbox_min_y, "
    "bbox_min_z, bbox_max_x, bbox_max_y, bbox_max_z, diagonal, area, "
    "face_count, symmetry_count, group_count, signature_count";

inline int64_t HashToInt(uint64_t h) { return static_cast<int64_t>(h); }
inline uint64_t IntToHash(int64_t v) { return static_cast<uint64_t>(v); }

// "<p>cls, <p>axis_point_x, ..." : the 17 IsometryParams columns.
std::string ParamColumns(std::string_view prefix);
// "?, ?, ..." with n placeholders.
std::string Placeholders(int n);
// Reads a row of kSummaryColumns. DataLoss for an unknown status or format
// or a negative count.
absl::StatusOr<PartSummary> ReadSummary(Reader& r);

}  // namespace isodex

#endif  // ISODEX_STORAGE_SQL_ROWS_H_
