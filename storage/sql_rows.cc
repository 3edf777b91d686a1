#include "storage/sql_rows.h"

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace isodex {

std::string ParamColumns(std::string_view prefix) {
  const absl::string_view p = Sv(prefix);
  return absl::StrCat(
      p, "cls, ", p, "axis_point_x, ", p, "axis_point_y, ", p, "axis_point_z, ",
      p, "axis_direction_x, ", p, "axis_direction_y, ", p, "axis_direction_z, ",
      p, "angle, ", p, "plane_point_x, ", p, "plane_point_y, ", p,
      "plane_point_z, ", p, "plane_normal_x, ", p, "plane_normal_y, ", p,
      "plane_normal_z, ", p, "translation_x, ", p, "translation_y, ", p,
      "translation_z");
}

std::string Placeholders(int n) {
  std::string out;
  for (int i = 0; i < n; ++i) absl::StrAppend(&out, i ? ", ?" : "?");
  return out;
}

absl::StatusOr<PartSummary> ReadSummary(Reader& r) {
  PartSummary s;
  s.key = r.Int();
  s.part_id = r.Text();
  s.source_path = r.Text();
  s.sha256 = r.Text();
  s.detector_version = r.Text();
  const std::string status = r.Text();
  if (!ParsePartStatus(status, &s.status))
    return absl::DataLossError(
        absl::StrCat("part has unknown status '", status, "'"));
  s.error = r.Text();
  s.indexed_at_unix = r.Int();
  s.format = static_cast<ModelFormat>(r.Int());
  s.source_unit = r.Text();
  s.unit_to_mm = r.Double();
  s.bbox = r.Box();
  s.diagonal = r.Double();
  s.area = r.Double();
  s.face_count = static_cast<int32_t>(r.Int());
  s.symmetry_count = static_cast<int32_t>(r.Int());
  s.group_count = static_cast<int32_t>(r.Int());
  s.signature_count = r.Int();
  const int format = static_cast<int>(s.format);
  if (format < 0 || format > static_cast<int>(ModelFormat::kBrep) || s.face_count < 0 ||
      s.symmetry_count < 0 || s.group_count < 0 || s.signature_count < 0)
    return absl::DataLossError(absl::StrCat("part '", s.part_id, "' has format ", format,
                                            ", counts ", s.face_count, "/", s.symmetry_count,
                                            "/", s.group_count, "/", s.signature_count,
                                            " (faces/symmetries/groups/signatures)"));
  return s;
}

}  // namespace isodex
