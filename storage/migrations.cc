#include "storage/migrations.h"

#include <sqlite3.h>

#include "absl/strings/str_cat.h"
#include "storage/sqlite_db.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// Version 1: parts, faces with their signatures, the detection (classes,
// clusters, symmetries with their patch faces, groups) and descriptors.
// Column meanings: docs/schema.md. Booleans are INTEGER 0/1, enums their
// persistent integer values, 64-bit hashes INTEGER (two's complement of
// the unsigned value), vectors little-endian float32 blobs.
constexpr std::string_view kSchemaV1 = R"sql(
PRAGMA application_id = 1230193752;  -- 0x49534458, "ISDX"

CREATE TABLE parts (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  part_id TEXT NOT NULL UNIQUE,
  source_path TEXT NOT NULL,
  model_path TEXT NOT NULL,
  sha256 TEXT NOT NULL,
  format INTEGER NOT NULL,
  source_unit TEXT NOT NULL,
  unit_to_mm REAL,
  bbox_min_x REAL, bbox_min_y REAL, bbox_min_z REAL,
  bbox_max_x REAL, bbox_max_y REAL, bbox_max_z REAL,
  diagonal REAL,
  area REAL,
  centroid_x REAL, centroid_y REAL, centroid_z REAL,
  face_count INTEGER NOT NULL,
  symmetry_count INTEGER NOT NULL,
  group_count INTEGER NOT NULL,
  detector_version TEXT NOT NULL,
  indexed_at INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('indexed', 'failed')),
  error TEXT NOT NULL,
  net_points INTEGER NOT NULL,
  pairing_points INTEGER NOT NULL,
  spacing REAL,
  seed INTEGER NOT NULL,
  read_ms REAL, sample_ms REAL, pair_ms REAL, cluster_ms REAL,
  validate_ms REAL, total_ms REAL,
  adjacency BLOB NOT NULL,
  signature_count INTEGER NOT NULL,
  signature_rows INTEGER NOT NULL,
  signature_hash INTEGER NOT NULL,
  global_dims INTEGER NOT NULL,
  global_hash INTEGER NOT NULL,
  face_descriptor_dims INTEGER NOT NULL,
  face_descriptor_rows INTEGER NOT NULL,
  face_descriptor_hash INTEGER NOT NULL,
  global_descriptor BLOB
);
CREATE INDEX parts_by_sha256 ON parts (sha256);
CREATE INDEX parts_by_status ON parts (status, part_id);

CREATE TABLE faces (
  part INTEGER NOT NULL REFERENCES parts (id) ON DELETE CASCADE,
  face_index INTEGER NOT NULL,
  surface INTEGER NOT NULL,
  reversed INTEGER NOT NULL,
  area REAL,
  bbox_min_x REAL, bbox_min_y REAL, bbox_min_z REAL,
  bbox_max_x REAL, bbox_max_y REAL, bbox_max_z REAL,
  signature_count INTEGER NOT NULL,
  descriptor BLOB,
  signatures BLOB,
  PRIMARY KEY (part, face_index)
);

CREATE TABLE isometry_classes (
  part INTEGER NOT NULL REFERENCES parts (id) ON DELETE CASCADE,
  ordinal INTEGER NOT NULL,
  cls INTEGER NOT NULL,
  votes INTEGER NOT NULL,
  noise INTEGER NOT NULL,
  PRIMARY KEY (part, ordinal)
);

CREATE TABLE clusters (
  part INTEGER NOT NULL,
  class_ordinal INTEGER NOT NULL,
  ordinal INTEGER NOT NULL,
  r_cls INTEGER NOT NULL,
  r_axis_point_x REAL, r_axis_point_y REAL, r_axis_point_z REAL,
  r_axis_direction_x REAL, r_axis_direction_y REAL, r_axis_direction_z REAL,
  r_angle REAL,
  r_plane_point_x REAL, r_plane_point_y REAL, r_plane_point_z REAL,
  r_plane_normal_x REAL, r_plane_normal_y REAL, r_plane_normal_z REAL,
  r_translation_x REAL, r_translation_y REAL, r_translation_z REAL,
  size INTEGER NOT NULL,
  spread REAL,
  symmetry INTEGER NOT NULL,
  PRIMARY KEY (part, class_ordinal, ordinal),
  FOREIGN KEY (part, class_ordinal)
    REFERENCES isometry_classes (part, ordinal) ON DELETE CASCADE
);

CREATE TABLE symmetries (
  part INTEGER NOT NULL REFERENCES parts (id) ON DELETE CASCADE,
  ordinal INTEGER NOT NULL,
  symmetry_id INTEGER NOT NULL,
  p_cls INTEGER NOT NULL,
  p_axis_point_x REAL, p_axis_point_y REAL, p_axis_point_z REAL,
  p_axis_direction_x REAL, p_axis_direction_y REAL, p_axis_direction_z REAL,
  p_angle REAL,
  p_plane_point_x REAL, p_plane_point_y REAL, p_plane_point_z REAL,
  p_plane_normal_x REAL, p_plane_normal_y REAL, p_plane_normal_z REAL,
  p_translation_x REAL, p_translation_y REAL, p_translation_z REAL,
  m_r00 REAL, m_r01 REAL, m_r02 REAL,
  m_r10 REAL, m_r11 REAL, m_r12 REAL,
  m_r20 REAL, m_r21 REAL, m_r22 REAL,
  m_t_x REAL, m_t_y REAL, m_t_z REAL,
  support INTEGER NOT NULL,
  rms_deviation REAL,
  coverage REAL,
  a_area REAL,
  a_points INTEGER NOT NULL,
  b_area REAL,
  b_points INTEGER NOT NULL,
  PRIMARY KEY (part, ordinal),
  UNIQUE (part, symmetry_id)
);
CREATE INDEX symmetries_by_class ON symmetries (p_cls);

CREATE TABLE symmetry_faces (
  part INTEGER NOT NULL,
  symmetry_ordinal INTEGER NOT NULL,
  side INTEGER NOT NULL CHECK (side IN (0, 1)),
  position INTEGER NOT NULL,
  face_index INTEGER NOT NULL,
  PRIMARY KEY (part, symmetry_ordinal, side, position),
  FOREIGN KEY (part, symmetry_ordinal)
    REFERENCES symmetries (part, ordinal) ON DELETE CASCADE
);

CREATE TABLE symmetry_groups (
  part INTEGER NOT NULL REFERENCES parts (id) ON DELETE CASCADE,
  ordinal INTEGER NOT NULL,
  group_type INTEGER NOT NULL,
  group_order INTEGER NOT NULL,
  axis_point_x REAL, axis_point_y REAL, axis_point_z REAL,
  axis_direction_x REAL, axis_direction_y REAL, axis_direction_z REAL,
  step_x REAL, step_y REAL, step_z REAL,
  PRIMARY KEY (part, ordinal)
);

CREATE TABLE group_members (
  part INTEGER NOT NULL,
  group_ordinal INTEGER NOT NULL,
  position INTEGER NOT NULL,
  symmetry_id INTEGER NOT NULL,
  PRIMARY KEY (part, group_ordinal, position),
  FOREIGN KEY (part, group_ordinal)
    REFERENCES symmetry_groups (part, ordinal) ON DELETE CASCADE
);
)sql";

// Version 2: continuous symmetry groups (issue 9) name the faces they map
// onto themselves, and every group records the share of the model it
// covers. Groups stored by version 1 read back with no faces and coverage
// 0 ("not computed").
constexpr char kSchemaV2[] = R"sql(
ALTER TABLE symmetry_groups ADD COLUMN coverage REAL NOT NULL DEFAULT 0;

CREATE TABLE group_faces (
  part INTEGER NOT NULL,
  group_ordinal INTEGER NOT NULL,
  position INTEGER NOT NULL,
  face INTEGER NOT NULL,
  PRIMARY KEY (part, group_ordinal, position),
  FOREIGN KEY (part, group_ordinal)
    REFERENCES symmetry_groups (part, ordinal) ON DELETE CASCADE
);
)sql";

// Version 3: the part's signatures in one quantised blob (layout 2,
// storage/record_codec.h), the spacing of that stored net when the
// indexer thinned it (0: as detected), and each symmetry's patch faces in
// one varint blob instead of a row per face. Rows of version 2 keep their
// per-face blobs of layout 1 (parts.signatures NULL) and their
// symmetry_faces rows (patch_faces NULL), and read as before.
constexpr std::string_view kSchemaV3 = R"sql(
ALTER TABLE parts ADD COLUMN signature_spacing REAL NOT NULL DEFAULT 0;
ALTER TABLE parts ADD COLUMN signatures BLOB;
ALTER TABLE symmetries ADD COLUMN patch_faces BLOB;
)sql";

// Version 4: the faces of a part, their descriptors and the face
// adjacency in one blob (face table, layout 1, storage/record_codec.h)
// instead of a row per face, and its detection (classes, clusters,
// symmetries, groups, reals as f32) in another instead of rows of six
// tables. Parts stored by version 3 keep their rows and adjacency column
// (face_table and detection NULL) and read as before; isodex compact
// rewrites them.
constexpr std::string_view kSchemaV4 = R"sql(
ALTER TABLE parts ADD COLUMN face_table BLOB;
ALTER TABLE parts ADD COLUMN detection BLOB;
)sql";

constexpr Migration kMigrations[] = {
    {1, "parts, faces, signatures, detection, descriptors", kSchemaV1},
    {2, "group faces and coverage", kSchemaV2},
    {3, "compact signatures and patch faces", kSchemaV3},
    {4, "face table and detection blobs", kSchemaV4},
};
static_assert(sizeof(kMigrations) / sizeof(kMigrations[0]) == kSchemaVersion,
              "one migration per schema version");

}  // namespace

absl::Span<const Migration> SchemaMigrations() { return kMigrations; }

absl::Status Migrate(Database& db, absl::Span<const Migration> chain,
                     int target) {
  for (size_t i = 0; i < chain.size(); ++i) {
    if (chain[i].version != static_cast<int>(i) + 1)
      return absl::InvalidArgumentError(
          absl::StrCat("migration chain: entry ", i, " has version ",
                       chain[i].version, ", expected ", i + 1));
  }
  if (target < 0 || target > static_cast<int>(chain.size()))
    return absl::InvalidArgumentError(absl::StrCat(
        "migration target ", target, " outside [0, ", chain.size(), "]"));
  // The version is read inside each step's write transaction, so two
  // processes opening the same new file do not both apply a step.
  while (true) {
    absl::StatusOr<Transaction> txn =
        Transaction::Begin(db, Transaction::Mode::kImmediate);
    if (!txn.ok()) return txn.status();
    absl::StatusOr<int64_t> current = db.QueryInt("PRAGMA user_version");
    if (!current.ok()) return current.status();
    if (*current > target)
      return absl::FailedPreconditionError(
          absl::StrCat("schema version ", *current, " is newer than ", target));
    if (*current == target) return txn->Commit();
    const int v = static_cast<int>(*current) + 1;
    const Migration& m = chain[v - 1];
    absl::Status status = db.Exec(m.sql);
    if (status.ok())
      status = db.Exec(absl::StrCat("PRAGMA user_version = ", v));
    if (status.ok()) status = txn->Commit();
    if (!status.ok())
      return absl::Status(
          status.code(),
          absl::StrCat("migration to schema version ", v, " (",
                       Sv(m.description), "): ", status.message()));
  }
}

absl::Status MigrateFile(const std::string& path,
                         absl::Span<const Migration> chain, int target) {
  absl::StatusOr<Database> db =
      Database::Open(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  if (!db.ok()) return db.status();
  return Migrate(*db, chain, target);
}

absl::StatusOr<std::string> DumpSchema(const std::string& path) {
  absl::StatusOr<Database> db = Database::Open(path, SQLITE_OPEN_READONLY);
  if (!db.ok()) return db.status();
  absl::StatusOr<Statement> stmt =
      db->Prepare("SELECT type, name, sql FROM sqlite_master ORDER BY name");
  if (!stmt.ok()) return stmt.status();
  std::string out;
  while (true) {
    absl::StatusOr<bool> row = stmt->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    absl::StrAppend(&out, stmt->ColumnText(0), " ", stmt->ColumnText(1), ": ",
                    stmt->ColumnText(2), "\n");
  }
  absl::StatusOr<int64_t> version = db->QueryInt("PRAGMA user_version");
  if (!version.ok()) return version.status();
  absl::StrAppend(&out, "user_version ", *version, "\n");
  return out;
}

}  // namespace isodex
