// The faces and detection of a part as schema versions 1-3 stored them
// (PostgreSQL versions 1-2): rows of faces, and rows of
// isometry_classes, clusters, symmetries (patch faces in their blob from
// version 3), symmetry_groups, group_members and group_faces. The store
// writes a detection blob since schema version 4 and reads these rows
// only for parts stored before; the tests write them to build such stores.
#ifndef ISODEX_TESTS_UTIL_LEGACY_ROWS_H_
#define ISODEX_TESTS_UTIL_LEGACY_ROWS_H_

#include <cstdint>

#include "absl/status/status.h"
#include "core/detection.h"
#include "storage/part_record.h"
#include "storage/sql_statement.h"

namespace isodex::testing {

// A row of `faces` per face of `r` as version 3 wrote them: f64 areas and
// boxes, f32 descriptors, the signatures left to parts.signatures.
absl::Status InsertFaceRows(SqlConnection& db, const PartRecord& r, int64_t key);

// `patch_faces_blob`: version 3's symmetries.patch_faces; false for
// version 2, whose patch faces are rows of symmetry_faces (not written).
absl::Status InsertDetectionRows(SqlConnection& db, const Detection& d, int64_t key,
                                 bool patch_faces_blob);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_LEGACY_ROWS_H_
