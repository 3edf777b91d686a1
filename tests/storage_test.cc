// Tests of the stores: the PartStore conformance suite (round trips of
// every stored object, atomic replacement, listing, change counter, values
// edited out of range) on SQLite and PostgreSQL; then each backend's own
// opening rules: schema and migrations, refusal of foreign, newer or
// damaged files or databases without writing to them.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "storage/migrations.h"
#include "storage/open_store.h"
#include "storage/pg_schema.h"
#include "storage/pg_store.h"
#include "storage/record_codec.h"
#include "storage/sqlite_db.h"
#include "storage/sqlite_store.h"
#include "storage/vector_rows.h"
#include "tests/util/files.h"
#include "tests/util/legacy_rows.h"
#include "tests/util/status_matchers.h"
#include "tests/util/storage_fixtures.h"
#include "tests/util/store_backends.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using ::isodex::testing::MakeRecord;
using ::isodex::testing::ReadAll;
using ::isodex::testing::RecordShape;
using ::isodex::testing::ScratchStore;
using ::isodex::testing::Shape;
using ::isodex::testing::StoreBackend;
using ::isodex::testing::BackendName;
using ::isodex::testing::WriteFile;

struct Edit {
  const char* sql;       // run on the store holding MakeRecord("p", 1)
  const char* expected;  // in the DataLoss message
};

// The conformance suite of PartStore, run on both backends.
class PartStoreTest : public ::testing::TestWithParam<StoreBackend> {
 protected:
  void SetUp() override { ASSERT_OK(scratch_.status()); }

  std::unique_ptr<PartStore> OpenOrDie(const OpenStoreOptions& o = {}) {
    absl::StatusOr<std::unique_ptr<PartStore>> store = OpenPartStore(scratch_.db(), o);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(*store) : nullptr;
  }

  // Each edit, run on a store holding MakeRecord("p", 1), makes Get("p")
  // DataLoss with a message naming edit.expected and `names_part`.
  template <size_t N>
  void ExpectEditsAreDataLoss(const Edit (&edits)[N], const char* names_part) {
    for (const Edit& e : edits) {
      SCOPED_TRACE(e.sql);
      { ASSERT_OK(OpenOrDie()->Put(MakeRecord("p", 1))); }  // replaces the edited one
      absl::StatusOr<int64_t> changed = scratch_.Exec(e.sql);
      ASSERT_OK(changed.status());
      ASSERT_GT(*changed, 0);
      auto store = OpenOrDie();
      absl::StatusOr<PartRecord> got = store->Get("p");
      EXPECT_TRUE(absl::IsDataLoss(got.status())) << got.status();
      EXPECT_NE(got.status().message().find(e.expected), absl::string_view::npos)
          << got.status();
      EXPECT_NE(got.status().message().find(names_part), absl::string_view::npos)
          << got.status();
    }
  }

  ScratchStore scratch_{GetParam(), "storage-test"};
};

INSTANTIATE_TEST_SUITE_P(Backends, PartStoreTest,
                         ::testing::Values(StoreBackend::kSqlite, StoreBackend::kPostgres),
                         [](const ::testing::TestParamInfo<StoreBackend>& info) {
                           return BackendName(info.param);
                         });

// The SQLite file itself: header, WAL, migrations of its history, damage.
class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override { path_ = (dir_ / "parts.db").string(); }

  std::unique_ptr<SqliteStore> OpenOrDie(const SqliteStoreOptions& o = {}) {
    absl::StatusOr<std::unique_ptr<SqliteStore>> store =
        SqliteStore::Open(path_, o);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(*store) : nullptr;
  }

  const testing::TempDir tmp_{"storage-test"};  // removed after the test
  const fs::path dir_ = tmp_.path();
  std::string path_;
};

// --- Equality of stored objects, field by field, exact ---

void ExpectBoxEq(const Box3& a, const Box3& b) {
  EXPECT_EQ(a.min, b.min);
  EXPECT_EQ(a.max, b.max);
}

void ExpectParamsEq(const IsometryParams& a, const IsometryParams& b) {
  EXPECT_EQ(a.cls, b.cls);
  EXPECT_EQ(a.axis_point, b.axis_point);
  EXPECT_EQ(a.axis_direction, b.axis_direction);
  EXPECT_EQ(a.angle, b.angle);
  EXPECT_EQ(a.plane_point, b.plane_point);
  EXPECT_EQ(a.plane_normal, b.plane_normal);
  EXPECT_EQ(a.translation, b.translation);
}

void ExpectPatchEq(const Patch& a, const Patch& b) {
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.area, b.area);
  EXPECT_EQ(a.points, b.points);
}

void ExpectRecordEq(const PartRecord& a, const PartRecord& b) {
  EXPECT_EQ(a.part_id, b.part_id);
  EXPECT_EQ(a.source_path, b.source_path);
  EXPECT_EQ(a.sha256, b.sha256);
  EXPECT_EQ(a.detector_version, b.detector_version);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.indexed_at_unix, b.indexed_at_unix);

  const ModelInfo &ma = a.model, &mb = b.model;
  EXPECT_EQ(ma.path, mb.path);
  EXPECT_EQ(ma.format, mb.format);
  EXPECT_EQ(ma.source_unit, mb.source_unit);
  EXPECT_EQ(ma.unit_to_mm, mb.unit_to_mm);
  ASSERT_EQ(ma.faces.size(), mb.faces.size());
  for (size_t i = 0; i < ma.faces.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(ma.faces[i].index, mb.faces[i].index);
    EXPECT_EQ(ma.faces[i].surface, mb.faces[i].surface);
    EXPECT_EQ(ma.faces[i].reversed, mb.faces[i].reversed);
    EXPECT_EQ(ma.faces[i].area, mb.faces[i].area);
    ExpectBoxEq(ma.faces[i].bbox, mb.faces[i].bbox);
  }
  EXPECT_EQ(ma.adjacency, mb.adjacency);
  ExpectBoxEq(ma.bbox, mb.bbox);
  EXPECT_EQ(ma.diagonal, mb.diagonal);
  EXPECT_EQ(ma.area, mb.area);
  EXPECT_EQ(ma.centroid, mb.centroid);

  const Detection &da = a.detection, &db = b.detection;
  ASSERT_EQ(da.classes.size(), db.classes.size());
  for (size_t c = 0; c < da.classes.size(); ++c) {
    SCOPED_TRACE(c);
    EXPECT_EQ(da.classes[c].cls, db.classes[c].cls);
    EXPECT_EQ(da.classes[c].votes, db.classes[c].votes);
    EXPECT_EQ(da.classes[c].noise, db.classes[c].noise);
    ASSERT_EQ(da.classes[c].clusters.size(), db.classes[c].clusters.size());
    for (size_t k = 0; k < da.classes[c].clusters.size(); ++k) {
      const ClusterSummary &x = da.classes[c].clusters[k],
                           &y = db.classes[c].clusters[k];
      ExpectParamsEq(x.representative, y.representative);
      EXPECT_EQ(x.size, y.size);
      EXPECT_EQ(x.spread, y.spread);
      EXPECT_EQ(x.symmetry, y.symmetry);
    }
  }
  ASSERT_EQ(da.symmetries.size(), db.symmetries.size());
  for (size_t s = 0; s < da.symmetries.size(); ++s) {
    SCOPED_TRACE(s);
    const Symmetry &x = da.symmetries[s], &y = db.symmetries[s];
    EXPECT_EQ(x.id, y.id);
    ExpectParamsEq(x.params, y.params);
    EXPECT_EQ(x.transform.rotation, y.transform.rotation);
    EXPECT_EQ(x.transform.translation, y.transform.translation);
    ExpectPatchEq(x.patch_a, y.patch_a);
    ExpectPatchEq(x.patch_b, y.patch_b);
    EXPECT_EQ(x.support, y.support);
    EXPECT_EQ(x.rms_deviation, y.rms_deviation);
    EXPECT_EQ(x.coverage, y.coverage);
  }
  ASSERT_EQ(da.groups.size(), db.groups.size());
  for (size_t g = 0; g < da.groups.size(); ++g) {
    SCOPED_TRACE(g);
    EXPECT_EQ(da.groups[g].type, db.groups[g].type);
    EXPECT_EQ(da.groups[g].order, db.groups[g].order);
    EXPECT_EQ(da.groups[g].members, db.groups[g].members);
    EXPECT_EQ(da.groups[g].axis_point, db.groups[g].axis_point);
    EXPECT_EQ(da.groups[g].axis_direction, db.groups[g].axis_direction);
    EXPECT_EQ(da.groups[g].step, db.groups[g].step);
    EXPECT_EQ(da.groups[g].faces, db.groups[g].faces);
    EXPECT_EQ(da.groups[g].coverage, db.groups[g].coverage);
  }
  EXPECT_EQ(da.timings.read_ms, db.timings.read_ms);
  EXPECT_EQ(da.timings.sample_ms, db.timings.sample_ms);
  EXPECT_EQ(da.timings.pair_ms, db.timings.pair_ms);
  EXPECT_EQ(da.timings.cluster_ms, db.timings.cluster_ms);
  EXPECT_EQ(da.timings.validate_ms, db.timings.validate_ms);
  EXPECT_EQ(da.timings.total_ms, db.timings.total_ms);
  EXPECT_EQ(da.net_points, db.net_points);
  EXPECT_EQ(da.pairing_points, db.pairing_points);
  EXPECT_EQ(da.spacing, db.spacing);
  EXPECT_EQ(da.seed, db.seed);

  ASSERT_EQ(a.signatures.size(), b.signatures.size());
  for (size_t f = 0; f < a.signatures.size(); ++f) {
    SCOPED_TRACE(f);
    EXPECT_EQ(a.signatures[f].face, b.signatures[f].face);
    ASSERT_EQ(a.signatures[f].points.size(), b.signatures[f].points.size());
    for (size_t p = 0; p < a.signatures[f].points.size(); ++p) {
      const StoredSignature &x = a.signatures[f].points[p],
                            &y = b.signatures[f].points[p];
      EXPECT_EQ(x.position, y.position);
      EXPECT_EQ(x.normal, y.normal);
      EXPECT_EQ(x.t1, y.t1);
      EXPECT_EQ(x.k1, y.k1);
      EXPECT_EQ(x.k2, y.k2);
      EXPECT_EQ(x.umbilic, y.umbilic);
      EXPECT_EQ(x.oriented, y.oriented);
    }
  }
  EXPECT_EQ(a.signature_spacing, b.signature_spacing);
  EXPECT_EQ(a.descriptors.global, b.descriptors.global);
  EXPECT_EQ(a.descriptors.per_face, b.descriptors.per_face);
}

// --- Opening ---

TEST_F(StoreTest, OpenCreatesCurrentSchemaInWalMode) {
  {
    auto store = OpenOrDie();
    ASSERT_NE(store, nullptr);
    EXPECT_EQ(store->schema_version(), kSchemaVersion);
    EXPECT_EQ(*store->Count(), 0);
  }
  const std::string bytes = ReadAll(path_);
  ASSERT_GE(bytes.size(), 100u);
  EXPECT_EQ(bytes.substr(0, 16), std::string("SQLite format 3\0", 16));
  // File format read/write versions 2 = WAL (SQLite file format, offset 18).
  EXPECT_EQ(bytes[18], 2);
  EXPECT_EQ(bytes[19], 2);
  // application_id, big-endian at offset 68: "ISDX".
  EXPECT_EQ(bytes.substr(68, 4), "ISDX");
  absl::StatusOr<std::string> schema = DumpSchema(path_);
  ASSERT_TRUE(schema.ok()) << schema.status();
  for (const char* table :
       {"table parts:", "table faces:", "table isometry_classes:",
        "table clusters:", "table symmetries:", "table symmetry_faces:",
        "table symmetry_groups:", "table group_members:"})
    EXPECT_NE(schema->find(table), std::string::npos) << table;
  EXPECT_NE(schema->find("user_version " + std::to_string(kSchemaVersion)),
            std::string::npos);
}

TEST_F(StoreTest, MissingFileWithoutCreateIsNotFound) {
  SqliteStoreOptions no_create;
  no_create.create = false;
  EXPECT_TRUE(absl::IsNotFound(SqliteStore::Open(path_, no_create).status()));
  SqliteStoreOptions read_only;
  read_only.read_only = true;
  EXPECT_TRUE(absl::IsNotFound(SqliteStore::Open(path_, read_only).status()));
  EXPECT_FALSE(fs::exists(path_));
}

TEST_F(StoreTest, RefusesFileThatIsNotSqliteAndLeavesItUntouched) {
  std::string junk;
  for (int i = 0; i < 5000; ++i) junk.push_back(static_cast<char>(i * 7 + 3));
  WriteFile(path_, junk);
  for (bool read_only : {false, true}) {
    SqliteStoreOptions o;
    o.read_only = read_only;
    absl::StatusOr<std::unique_ptr<SqliteStore>> store =
        SqliteStore::Open(path_, o);
    EXPECT_TRUE(absl::IsFailedPrecondition(store.status())) << store.status();
    EXPECT_NE(store.status().message().find("not a SQLite database"),
              absl::string_view::npos);
  }
  EXPECT_EQ(ReadAll(path_), junk);
  EXPECT_FALSE(fs::exists(path_ + "-wal"));
  EXPECT_FALSE(fs::exists(path_ + "-shm"));
}

TEST_F(StoreTest, RefusesNewerSchemaAndLeavesItUntouched) {
  std::vector<Migration> future(SchemaMigrations().begin(),
                                SchemaMigrations().end());
  future.push_back({kSchemaVersion + 1, "from the future",
                    "CREATE TABLE future_things (x INTEGER);"});
  ASSERT_OK(MigrateFile(path_, future, kSchemaVersion + 1));
  const std::string before = ReadAll(path_);
  for (bool read_only : {false, true}) {
    SqliteStoreOptions o;
    o.read_only = read_only;
    absl::StatusOr<std::unique_ptr<SqliteStore>> store =
        SqliteStore::Open(path_, o);
    EXPECT_TRUE(absl::IsFailedPrecondition(store.status())) << store.status();
    EXPECT_NE(store.status().message().find("newer"), absl::string_view::npos)
        << store.status();
  }
  EXPECT_EQ(ReadAll(path_), before);
}

TEST_F(StoreTest, RefusesSqliteDatabaseOfAnotherApplication) {
  const Migration foreign[] = {{1, "someone else's", "CREATE TABLE t (x);"}};
  ASSERT_OK(MigrateFile(path_, foreign, 1));
  const std::string before = ReadAll(path_);
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(path_);
  EXPECT_TRUE(absl::IsFailedPrecondition(store.status())) << store.status();
  EXPECT_EQ(ReadAll(path_), before);
}

TEST_F(StoreTest, ReadOnlyRefusesWritesAndNeverWrites) {
  const PartRecord record = MakeRecord("p1", 1);
  {
    auto store = OpenOrDie();
    ASSERT_OK(store->Put(record));
  }
  const std::string before = ReadAll(path_);
  {
    SqliteStoreOptions o;
    o.read_only = true;
    auto store = OpenOrDie(o);
    ASSERT_NE(store, nullptr);
    absl::StatusOr<PartRecord> got = store->Get("p1");
    ASSERT_TRUE(got.ok()) << got.status();
    ExpectRecordEq(record, *got);
    EXPECT_TRUE(absl::IsFailedPrecondition(store->Put(record)));
    EXPECT_TRUE(absl::IsFailedPrecondition(store->Delete("p1")));
  }
  EXPECT_EQ(ReadAll(path_), before);
}

// --- Migrations ---

constexpr Migration kToyChain[] = {
    {1, "kv table", "CREATE TABLE kv (k TEXT PRIMARY KEY, v INTEGER);"},
    {2, "seed rows", "INSERT INTO kv VALUES ('a', 1), ('b', 2);"},
    {3, "add column", "ALTER TABLE kv ADD COLUMN note TEXT DEFAULT 'x';"},
};

TEST_F(StoreTest, MigrationRunnerAppliesEachStepOnceInOrder) {
  const std::string stepwise = (dir_ / "stepwise.db").string();
  const std::string direct = (dir_ / "direct.db").string();
  for (int target = 0; target <= 3; ++target)
    ASSERT_TRUE(MigrateFile(stepwise, kToyChain, target).ok()) << target;
  ASSERT_OK(MigrateFile(direct, kToyChain, 3));
  // Re-running at the reached version is a no-op (no duplicate inserts,
  // which the primary key would refuse).
  ASSERT_OK(MigrateFile(direct, kToyChain, 3));
  absl::StatusOr<std::string> a = DumpSchema(stepwise);
  absl::StatusOr<std::string> b = DumpSchema(direct);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*a, *b);
  EXPECT_NE(a->find("note TEXT"), std::string::npos);
  EXPECT_NE(a->find("user_version 3"), std::string::npos);
  // No downgrade.
  EXPECT_TRUE(absl::IsFailedPrecondition(MigrateFile(direct, kToyChain, 2)));
}

TEST_F(StoreTest, FailedMigrationRollsBackToThePreviousVersion) {
  const Migration chain[] = {
      {1, "ok", "CREATE TABLE a (x);"},
      {2, "fails halfway",
       "CREATE TABLE b (x); INSERT INTO missing VALUES (1);"},
  };
  absl::Status status = MigrateFile(path_, chain, 2);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("schema version 2"), absl::string_view::npos)
      << status;
  absl::StatusOr<std::string> schema = DumpSchema(path_);
  ASSERT_OK(schema);
  EXPECT_NE(schema->find("table a:"), std::string::npos);
  EXPECT_EQ(schema->find("table b:"), std::string::npos);
  EXPECT_NE(schema->find("user_version 1"), std::string::npos);
}

TEST_F(StoreTest, MigrationChainMustBeContiguous) {
  const Migration gap[] = {{1, "one", "CREATE TABLE a (x);"},
                           {3, "three", "CREATE TABLE c (x);"}};
  EXPECT_TRUE(absl::IsInvalidArgument(MigrateFile(path_, gap, 2)));
}

TEST_F(StoreTest, OpensAndMigratesFromEveryEarlierSchemaVersion) {
  const std::string fresh = (dir_ / "fresh.db").string();
  { ASSERT_NE(SqliteStore::Open(fresh).value(), nullptr); }
  const std::string fresh_schema = DumpSchema(fresh).value();
  const PartRecord record = MakeRecord("migrated", 5);
  for (int version = 0; version < kSchemaVersion; ++version) {
    SCOPED_TRACE(version);
    const std::string old =
        (dir_ / ("v" + std::to_string(version) + ".db")).string();
    if (version == 0) {
      WriteFile(old, "");  // an empty file is SQLite's empty database
    } else {
      ASSERT_OK(MigrateFile(old, SchemaMigrations(), version));
    }
    {
      absl::StatusOr<std::unique_ptr<SqliteStore>> store =
          SqliteStore::Open(old);
      ASSERT_TRUE(store.ok()) << store.status();
      EXPECT_EQ((*store)->schema_version(), kSchemaVersion);
      ASSERT_OK((*store)->Put(record));
      ExpectRecordEq(record, (*store)->Get("migrated").value());
    }
    EXPECT_EQ(DumpSchema(old).value(), fresh_schema);
  }
}

// The column names of `table` in `db`, comma-separated.
std::string ColumnList(Database& db, const std::string& table) {
  Statement stmt = db.Prepare("PRAGMA main.table_info(" + table + ")").value();
  std::string out;
  while (stmt.Step().value()) out += (out.empty() ? "" : ", ") + stmt.ColumnText(1);
  return out;
}

// A database of schema version 2 holding `record` as version 2 stored it
// (signatures as per-face blobs of layout 1, patch faces as rows of
// symmetry_faces): the tables of a current store's copy of it, less the
// columns version 3 added.
void WriteVersion2Database(const std::string& path, const std::string& scratch,
                           const PartRecord& record) {
  { ASSERT_OK(SqliteStore::Open(scratch).value()->Put(record)); }
  ASSERT_OK(MigrateFile(path, SchemaMigrations(), 2));
  Database db = Database::Open(path, SQLITE_OPEN_READWRITE).value();
  ASSERT_OK(db.Exec("ATTACH DATABASE '" + scratch + "' AS src"));
  ASSERT_OK(db.Exec("BEGIN"));
  for (const std::string table : {"parts", "faces", "isometry_classes", "clusters", "symmetries",
                                  "symmetry_groups", "group_members", "group_faces"}) {
    const std::string columns = ColumnList(db, table);
    ASSERT_OK(db.Exec("INSERT INTO main." + table + " (" + columns + ") SELECT " + columns +
                      " FROM src." + table));
  }
  const int64_t key = db.QueryInt("SELECT id FROM main.parts").value();
  // A row per face (the current store keeps them in its face table), with
  // f32 descriptors and layout-1 signatures; the adjacency in its column.
  {
    Statement up = db.Prepare("UPDATE main.parts SET adjacency = ?").value();
    ASSERT_OK(up.BindBlob(1, EncodeAdjacency(record.model.adjacency)));
    ASSERT_OK(up.Run());
  }
  for (const FaceInfo& f : record.model.faces) {
    const FaceSignatures* sig = nullptr;
    for (const FaceSignatures& g : record.signatures)
      if (g.face == f.index) sig = &g;
    Statement in = db.Prepare(
        "INSERT INTO main.faces (part, face_index, surface, reversed, area, bbox_min_x, "
        "bbox_min_y, bbox_min_z, bbox_max_x, bbox_max_y, bbox_max_z, signature_count, "
        "descriptor, signatures) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)").value();
    int i = 1;
    ASSERT_OK(in.BindInt(i++, key));
    ASSERT_OK(in.BindInt(i++, f.index));
    ASSERT_OK(in.BindInt(i++, static_cast<int>(f.surface)));
    ASSERT_OK(in.BindInt(i++, f.reversed ? 1 : 0));
    ASSERT_OK(in.BindDouble(i++, f.area));
    for (int k = 0; k < 3; ++k) ASSERT_OK(in.BindDouble(i++, f.bbox.min[k]));
    for (int k = 0; k < 3; ++k) ASSERT_OK(in.BindDouble(i++, f.bbox.max[k]));
    ASSERT_OK(in.BindInt(i++, sig ? static_cast<int64_t>(sig->points.size()) : 0));
    ASSERT_OK(in.BindBlob(i++, EncodeFloats(record.descriptors.per_face[f.index])));
    if (sig) {
      ASSERT_OK(in.BindBlob(i++, EncodeSignatures(sig->points)));
    } else {
      ASSERT_OK(in.BindNull(i++));
    }
    ASSERT_OK(in.Run());
  }
  ASSERT_OK(testing::InsertDetectionRows(db, record.detection, key, /*patch_faces_blob=*/false));
  const ChunkStamp stamp = StampOf(SignatureChunk(0, record.signatures));
  ASSERT_OK(db.Exec(absl::StrCat("UPDATE main.parts SET signature_hash = ",
                                 static_cast<int64_t>(stamp.hash))));
  for (size_t s = 0; s < record.detection.symmetries.size(); ++s) {
    const Symmetry& y = record.detection.symmetries[s];
    const std::vector<int32_t>* sides[2] = {&y.patch_a.faces, &y.patch_b.faces};
    for (int side = 0; side < 2; ++side)
      for (size_t p = 0; p < sides[side]->size(); ++p)
        ASSERT_OK(db.Exec(absl::StrCat(
            "INSERT INTO main.symmetry_faces (part, symmetry_ordinal, side, position, "
            "face_index) VALUES (", key, ", ", s, ", ", side, ", ", p, ", ", (*sides[side])[p],
            ")")));
  }
  ASSERT_OK(db.Exec("COMMIT"));
  ASSERT_OK(db.Exec("DETACH DATABASE src"));
}

TEST_F(StoreTest, Version2DatabaseIsMigratedAndReadsAsItWasStored) {
  const std::string v2 = (dir_ / "v2-only.db").string();
  ASSERT_OK(MigrateFile(v2, SchemaMigrations(), 2));
  const std::string v2_schema = DumpSchema(v2).value();
  // Signatures version 2 stored exactly (f32, not on layout 2's grid), and
  // so are areas (f64, not floats) and descriptors.
  PartRecord old = MakeRecord("old", 7);
  old.model.faces[0].area += 1e-9;
  old.descriptors.per_face[1][2] += 1e-4f;
  old.detection.symmetries[0].coverage += 1e-12;  // and detection reals (f64, not f32)
  old.signature_spacing = 0.0;  // no such column in version 2
  for (FaceSignatures& f : old.signatures)
    for (StoredSignature& s : f.points) s.position += Eigen::Vector3f(1e-4f, -3e-5f, 7e-6f);
  WriteVersion2Database(path_, (dir_ / "scratch.db").string(), old);
  ASSERT_EQ(DumpSchema(path_).value(), v2_schema);
  const std::string fresh = (dir_ / "fresh.db").string();
  { ASSERT_NE(SqliteStore::Open(fresh).value(), nullptr); }

  auto store = OpenOrDie();  // migrates to the current version
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(store->schema_version(), kSchemaVersion);
  ExpectRecordEq(old, store->Get("old").value());
  const int64_t key = store->GetSummary("old").value().key;
  const VectorChunk chunk = store->ReadVectorChunk(VectorKind::kSignature, key).value();
  EXPECT_EQ(chunk.values, SignatureChunk(key, old.signatures).values);
  // Stored again (isodex compact), it takes the compact form.
  ASSERT_OK(store->Put(store->Get("old").value()));
  PartRecord compact = old;
  compact.signatures = QuantisedSignatures(old.signatures);
  QuantiseFaceTable(&compact);
  QuantiseDetection(&compact.detection);
  ExpectRecordEq(compact, store->Get("old").value());
  EXPECT_NE(compact.detection.symmetries[0].coverage, old.detection.symmetries[0].coverage);
  EXPECT_NE(compact.model.faces[0].area, old.model.faces[0].area);
  EXPECT_EQ(compact.descriptors.per_face[1][2], old.descriptors.per_face[1][2]);  // f32 as stored
  // No face or detection rows are left of it: the blobs replaced them.
  {
    Database db = Database::Open(path_, SQLITE_OPEN_READONLY).value();
    for (const char* table : {"faces", "isometry_classes", "clusters", "symmetries",
                              "symmetry_groups", "group_members", "group_faces"})
      EXPECT_EQ(db.QueryInt(absl::StrCat("SELECT count(*) FROM ", table)).value(), 0) << table;
    EXPECT_EQ(db.QueryInt("SELECT count(*) FROM parts WHERE detection IS NULL").value(), 0);
    EXPECT_EQ(db.QueryInt("SELECT count(*) FROM parts WHERE face_table IS NULL").value(), 0);
  }
  ASSERT_OK(store->Put(MakeRecord("new", 8)));
  ExpectRecordEq(MakeRecord("new", 8), store->Get("new").value());
  EXPECT_OK(store->CheckIntegrity());
  store.reset();
  EXPECT_EQ(DumpSchema(path_).value(), DumpSchema(fresh).value());
}

TEST_F(StoreTest, ReadOnlyOpenOfAnOlderSchemaAsksForMigration) {
  WriteFile(path_, "");  // version 0
  SqliteStoreOptions o;
  o.read_only = true;
  EXPECT_TRUE(absl::IsFailedPrecondition(SqliteStore::Open(path_, o).status()));
  EXPECT_EQ(ReadAll(path_), "");
}

// --- Round trips ---

TEST_P(PartStoreTest, RoundTripsEveryStoredObject) {
  auto store = OpenOrDie();
  const PartRecord record = MakeRecord("bracket-17", 42);
  ASSERT_OK(store->Put(record));
  absl::StatusOr<PartRecord> got = store->Get("bracket-17");
  ASSERT_TRUE(got.ok()) << got.status();
  ExpectRecordEq(record, *got);

  absl::StatusOr<PartSummary> s = store->GetSummary("bracket-17");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_GT(s->key, 0);
  EXPECT_EQ(s->part_id, record.part_id);
  EXPECT_EQ(s->source_path, record.source_path);
  EXPECT_EQ(s->sha256, record.sha256);
  EXPECT_EQ(s->detector_version, record.detector_version);
  EXPECT_EQ(s->status, record.status);
  EXPECT_EQ(s->indexed_at_unix, record.indexed_at_unix);
  EXPECT_EQ(s->format, record.model.format);
  EXPECT_EQ(s->source_unit, record.model.source_unit);
  EXPECT_EQ(s->unit_to_mm, record.model.unit_to_mm);
  ExpectBoxEq(s->bbox, record.model.bbox);
  EXPECT_EQ(s->diagonal, record.model.diagonal);
  EXPECT_EQ(s->area, record.model.area);
  EXPECT_EQ(s->face_count, 6);
  EXPECT_EQ(s->symmetry_count, 3);
  EXPECT_EQ(s->group_count, 3);  // cyclic, mirror, revolution
  EXPECT_EQ(s->signature_count, 5 * 20);  // face 1 has none
  absl::StatusOr<PartSummary> by_key = store->GetSummaryByKey(s->key);
  ASSERT_OK(by_key);
  EXPECT_EQ(by_key->part_id, "bracket-17");
}

TEST_P(PartStoreTest, RoundTripsFailedPartsAndSpecialValues) {
  auto store = OpenOrDie();
  PartRecord failed;
  failed.part_id = "broken";
  failed.source_path = "/data/broken.igs";
  failed.sha256 = "abc";
  failed.status = PartStatus::kFailed;
  failed.error = "reader: no shape in file";
  failed.indexed_at_unix = -5;  // before the epoch still stores
  ASSERT_OK(store->Put(failed));
  ExpectRecordEq(failed, store->Get("broken").value());

  PartRecord odd = MakeRecord("odd", 3, Shape(2, 0, 1, 0, 0));
  odd.model.faces[0].bbox = Box3();  // empty box: infinities
  odd.detection.symmetries[0].rms_deviation =
      std::numeric_limits<double>::quiet_NaN();
  ASSERT_OK(store->Put(odd));
  PartRecord got = store->Get("odd").value();
  EXPECT_TRUE(got.model.faces[0].bbox.IsEmpty());
  EXPECT_TRUE(std::isnan(got.detection.symmetries[0].rms_deviation));
  got.detection.symmetries[0].rms_deviation = 0.0;
  odd.detection.symmetries[0].rms_deviation = 0.0;
  ExpectRecordEq(odd, got);
  // An empty signature list of a face is kept as such.
  ASSERT_EQ(got.signatures.size(), 1u);
  EXPECT_EQ(got.signatures[0].face, 0);
  EXPECT_TRUE(got.signatures[0].points.empty());
}

TEST_F(StoreTest, SignaturesFromNetGroupsByFace) {
  SampleNet net;
  for (int i = 0; i < 5; ++i) {
    SamplePoint p;
    p.face = i < 2 ? 3 : 1;
    p.position = Vec3(i, 0.5, -i);
    p.k1 = 0.25 * i;
    p.k2 = -0.125;
    p.umbilic = i == 4;
    net.points.push_back(p);
  }
  const std::vector<FaceSignatures> faces = SignaturesFromNet(net);
  ASSERT_EQ(faces.size(), 2u);
  EXPECT_EQ(faces[0].face, 1);
  EXPECT_EQ(faces[1].face, 3);
  ASSERT_EQ(faces[0].points.size(), 3u);
  ASSERT_EQ(faces[1].points.size(), 2u);
  EXPECT_EQ(faces[0].points[0].position, Eigen::Vector3f(2, 0.5f, -2));
  EXPECT_EQ(faces[0].points[2].k1, 1.0f);
  EXPECT_TRUE(faces[0].points[2].umbilic);
  EXPECT_FALSE(faces[1].points[1].umbilic);
}

// --- Replacement, validation, deletion ---

TEST_P(PartStoreTest, PutReplacesAtomically) {
  auto store = OpenOrDie();
  ASSERT_OK(store->Put(MakeRecord("p", 1)));
  const int64_t first_key = store->GetSummary("p").value().key;
  const PartRecord second = MakeRecord("p", 2, Shape(3, 5, 1));
  ASSERT_OK(store->Put(second));
  ExpectRecordEq(second, store->Get("p").value());
  EXPECT_EQ(*store->Count(), 1);
  EXPECT_NE(store->GetSummary("p").value().key, first_key);
  EXPECT_TRUE(absl::IsNotFound(store->GetSummaryByKey(first_key).status()));

  // A failure in the middle of the transaction (duplicate symmetry id,
  // refused by a UNIQUE constraint after the old rows were deleted) leaves
  // the previous record intact.
  PartRecord bad = MakeRecord("p", 3);
  bad.detection.symmetries[2].id = bad.detection.symmetries[0].id;
  absl::Status status = store->Put(bad);
  EXPECT_TRUE(absl::IsInvalidArgument(status)) << status;
  ExpectRecordEq(second, store->Get("p").value());
}

TEST_P(PartStoreTest, PutRejectsInconsistentRecords) {
  auto store = OpenOrDie();
  const PartRecord good = MakeRecord("p", 1);
  ASSERT_OK(store->Put(good));
  std::vector<PartRecord> bad(6, good);
  bad[0].part_id = "";
  bad[1].signatures.back().face = 99;                     // no such face
  std::swap(bad[2].signatures[0], bad[2].signatures[1]);  // unsorted
  bad[3].descriptors.per_face.pop_back();                 // not one per face
  bad[4].descriptors.per_face[2].push_back(1.0f);         // unequal dimension
  bad[5].model.faces[2].index = 7;  // faces out of index order
  for (size_t i = 0; i < bad.size(); ++i) {
    absl::Status status = store->Put(bad[i]);
    EXPECT_TRUE(absl::IsInvalidArgument(status)) << i << ": " << status;
  }
  ExpectRecordEq(good, store->Get("p").value());
}

TEST_P(PartStoreTest, DescriptorDimensionIsFixedPerStore) {
  auto store = OpenOrDie();
  ASSERT_OK(store->Put(MakeRecord("a", 1, Shape(6, 20, 3, 8, 4))));
  EXPECT_EQ(*store->VectorDims(VectorKind::kGlobalDescriptor), 8);
  EXPECT_EQ(*store->VectorDims(VectorKind::kFaceDescriptor), 4);
  EXPECT_EQ(*store->VectorDims(VectorKind::kSignature), kSignatureDims);
  EXPECT_TRUE(absl::IsInvalidArgument(
      store->Put(MakeRecord("b", 2, Shape(6, 20, 3, 5, 4)))));
  EXPECT_TRUE(absl::IsInvalidArgument(
      store->Put(MakeRecord("b", 2, Shape(6, 20, 3, 8, 3)))));
  // Without descriptors a part is always accepted.
  EXPECT_OK(store->Put(MakeRecord("c", 3, Shape(6, 20, 3, 0, 0))));
  // The only holder of a dimension may change it by replacement.
  EXPECT_OK(store->Put(MakeRecord("a", 1, Shape(6, 20, 3, 5, 4))));
  EXPECT_EQ(*store->VectorDims(VectorKind::kGlobalDescriptor), 5);
}

TEST_P(PartStoreTest, DeleteRemovesEverythingOfThePart) {
  auto store = OpenOrDie();
  ASSERT_OK(store->Put(MakeRecord("keep", 1)));
  ASSERT_OK(store->Put(MakeRecord("drop", 2)));
  const int64_t key = store->GetSummary("drop").value().key;
  ASSERT_OK(store->Delete("drop"));
  EXPECT_TRUE(absl::IsNotFound(store->Get("drop").status()));
  EXPECT_TRUE(absl::IsNotFound(store->GetSummary("drop").status()));
  EXPECT_TRUE(absl::IsNotFound(store->Delete("drop")));
  EXPECT_TRUE(absl::IsNotFound(
      store->ReadVectorChunk(VectorKind::kSignature, key).status()));
  EXPECT_EQ(*store->Count(), 1);
  // The cascade left no orphans behind.
  EXPECT_OK(CheckStoreIntegrity(*store));
  ExpectRecordEq(MakeRecord("keep", 1), store->Get("keep").value());
}

// --- Listing and lookups ---

TEST_P(PartStoreTest, ListsInPagesWithOpaqueTokens) {
  auto store = OpenOrDie();
  std::vector<std::string> ids, failed_ids;
  const RecordShape tiny = Shape(1, 1, 0);
  for (int i = 0; i < 25; ++i) {
    PartRecord r = MakeRecord("part-" + std::to_string(100 + i), i, tiny);
    if (i % 3 == 0) {
      r.status = PartStatus::kFailed;
      r.error = "boom";
      failed_ids.push_back(r.part_id);
    }
    ids.push_back(r.part_id);
    ASSERT_OK(store->Put(r));
  }
  std::vector<std::string> seen;
  ListOptions o;
  o.page_size = 7;
  int pages = 0;
  do {
    absl::StatusOr<ListPage> page = store->List(o);
    ASSERT_TRUE(page.ok()) << page.status();
    ++pages;
    EXPECT_LE(page->parts.size(), 7u);
    for (const PartSummary& s : page->parts) seen.push_back(s.part_id);
    o.page_token = page->next_page_token;
  } while (!o.page_token.empty());
  EXPECT_EQ(pages, 4);
  EXPECT_EQ(seen, ids);

  ListOptions only_failed;
  only_failed.status = PartStatus::kFailed;
  only_failed.page_size = 1000;
  std::vector<std::string> failed_seen;
  const ListPage failed_page = store->List(only_failed).value();
  for (const PartSummary& s : failed_page.parts) {
    EXPECT_EQ(s.error, "boom");
    failed_seen.push_back(s.part_id);
  }
  EXPECT_EQ(failed_seen, failed_ids);
  EXPECT_EQ(*store->Count(PartStatus::kFailed), 9);
  EXPECT_EQ(*store->Count(PartStatus::kIndexed), 16);
  EXPECT_EQ(*store->Count(), 25);

  ListOptions bad;
  bad.page_token = "not a token";
  EXPECT_TRUE(absl::IsInvalidArgument(store->List(bad).status()));
  bad.page_token = "";
  bad.page_size = 0;
  EXPECT_TRUE(absl::IsInvalidArgument(store->List(bad).status()));
}

TEST_P(PartStoreTest, FindsPartsBySha256) {
  auto store = OpenOrDie();
  // MakeRecord's sha256 is "sha-" + seed % 7.
  ASSERT_OK(store->Put(MakeRecord("b", 8)));
  ASSERT_OK(store->Put(MakeRecord("a", 1)));
  ASSERT_OK(store->Put(MakeRecord("c", 2)));
  EXPECT_EQ(store->FindBySha256("sha-1").value(),
            (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(store->FindBySha256("sha-2").value(),
            (std::vector<std::string>{"c"}));
  EXPECT_TRUE(store->FindBySha256("sha-3").value().empty());
}

TEST_P(PartStoreTest, SecondConnectionSeesCommittedParts) {
  auto writer = OpenOrDie();
  auto reader = OpenOrDie();
  ASSERT_NE(reader, nullptr);
  EXPECT_TRUE(absl::IsNotFound(reader->Get("p").status()));
  ASSERT_OK(writer->Put(MakeRecord("p", 1)));
  ExpectRecordEq(MakeRecord("p", 1), reader->Get("p").value());
}

TEST_P(PartStoreTest, ChangeCounterMovesWithOtherConnectionsChanges) {
  auto writer = OpenOrDie();
  auto reader = OpenOrDie();
  ASSERT_NE(reader, nullptr);
  const int64_t before = reader->ChangeCounter().value();
  EXPECT_EQ(reader->ChangeCounter().value(), before) << "nothing changed";
  ASSERT_OK(writer->Put(MakeRecord("p", 1)));
  const int64_t after_put = reader->ChangeCounter().value();
  EXPECT_NE(after_put, before);
  ASSERT_OK(writer->Delete("p"));
  EXPECT_NE(reader->ChangeCounter().value(), after_put);
  // The writer's own changes do not move its counter; reads move nothing.
  const int64_t mine = writer->ChangeCounter().value();
  ASSERT_OK(writer->Put(MakeRecord("q", 2)));
  EXPECT_EQ(writer->ChangeCounter().value(), mine);
  const int64_t seen = reader->ChangeCounter().value();
  ASSERT_TRUE(reader->Get("q").ok());
  EXPECT_EQ(reader->ChangeCounter().value(), seen);
}

// --- Vector sources ---

TEST_P(PartStoreTest, VectorChunksAreTheRowsOfTheStoredRecord) {
  auto store = OpenOrDie();
  const PartRecord a = MakeRecord("a", 1), b = MakeRecord("b", 2);
  ASSERT_OK(store->Put(a));
  ASSERT_OK(store->Put(b));
  const int64_t ka = store->GetSummary("a").value().key;
  const int64_t kb = store->GetSummary("b").value().key;
  for (VectorKind kind : {VectorKind::kSignature, VectorKind::kGlobalDescriptor,
                          VectorKind::kFaceDescriptor}) {
    SCOPED_TRACE(VectorKindName(kind));
    const VectorChunk ca = ChunkOf(kind, ka, a), cb = ChunkOf(kind, kb, b);
    EXPECT_EQ(store->ListVectorChunks(kind).value(),
              (std::vector<ChunkStamp>{StampOf(ca), StampOf(cb)}));
    const VectorChunk read = store->ReadVectorChunk(kind, ka).value();
    EXPECT_EQ(read.key, ka);
    EXPECT_EQ(read.dims, ca.dims);
    EXPECT_EQ(read.ids, ca.ids);
    EXPECT_EQ(read.values, ca.values);
  }
  // Signature rows: non-umbilic points, ids (key, position in the part).
  const VectorChunk sig = ChunkOf(VectorKind::kSignature, ka, a);
  EXPECT_EQ(sig.rows(), 5 * 18);  // 2 of each face's 20 points are umbilic
  EXPECT_EQ(RowKey(sig.ids[0]), ka);
  EXPECT_EQ(RowLocal(sig.ids[3]), 4u);  // point 3 is umbilic, skipped
  const auto f = SignatureFeature(a.signatures[0].points[4]);
  EXPECT_EQ(sig.values[6], f[0]);
  EXPECT_EQ(sig.values[7], f[1]);
}

TEST_P(PartStoreTest, ReadsTheChunksOfManyPartsAtOnce) {
  auto store = OpenOrDie();
  const PartRecord a = MakeRecord("a", 1), b = MakeRecord("b", 2);
  ASSERT_OK(store->Put(a));
  ASSERT_OK(store->Put(b));
  const int64_t ka = store->GetSummary("a").value().key;
  const int64_t kb = store->GetSummary("b").value().key;
  for (VectorKind kind : {VectorKind::kSignature, VectorKind::kGlobalDescriptor,
                          VectorKind::kFaceDescriptor}) {
    SCOPED_TRACE(VectorKindName(kind));
    // In the order asked for; a key no part has is left out.
    absl::StatusOr<std::vector<VectorChunk>> chunks =
        store->ReadVectorChunks(kind, {kb, ka + kb + 100, ka});
    ASSERT_OK(chunks.status());
    ASSERT_EQ(chunks->size(), 2u);
    const VectorChunk want_b = ChunkOf(kind, kb, b), want_a = ChunkOf(kind, ka, a);
    EXPECT_EQ((*chunks)[0].key, kb);
    EXPECT_EQ((*chunks)[0].values, want_b.values);
    EXPECT_EQ((*chunks)[1].key, ka);
    EXPECT_EQ((*chunks)[1].ids, want_a.ids);
    EXPECT_EQ((*chunks)[1].values, want_a.values);
  }
}

// --- Damage ---

// Overwrites the second half of a closed store's file (where the signature
// blobs live) with garbage.
std::string DamageSecondHalf(const std::string& path) {
  std::string bytes = ReadAll(path);
  for (size_t i = bytes.size() / 2; i < bytes.size(); ++i)
    bytes[i] = static_cast<char>(0xA5 ^ (i * 31));
  WriteFile(path, bytes);
  return bytes;
}

TEST_F(StoreTest, DamagedDatabaseGivesClearErrorsAndIsNeverWritten) {
  {
    auto store = OpenOrDie();
    for (int i = 0; i < 4; ++i)
      ASSERT_OK(store->Put(
          MakeRecord("p" + std::to_string(i), i, Shape(10, 200, 3))));
  }
  ASSERT_FALSE(fs::exists(path_ + "-wal"));  // checkpointed on close
  const std::string damaged = DamageSecondHalf(path_);
  {
    absl::StatusOr<std::unique_ptr<SqliteStore>> opened =
        SqliteStore::Open(path_);
    // The schema pages are intact, so the damage shows where it is read.
    ASSERT_TRUE(opened.ok()) << opened.status();
    SqliteStore& store = **opened;
    int data_loss = 0;
    for (int i = 0; i < 4; ++i) {
      absl::StatusOr<PartRecord> got = store.Get("p" + std::to_string(i));
      EXPECT_TRUE(got.ok() || absl::IsDataLoss(got.status())) << got.status();
      data_loss += absl::IsDataLoss(got.status());
    }
    EXPECT_GT(data_loss, 0);
    absl::Status check = store.CheckIntegrity();
    EXPECT_TRUE(absl::IsDataLoss(check)) << check;
    // Once damage is seen, writes are refused.
    absl::Status put = store.Put(MakeRecord("new", 9));
    EXPECT_TRUE(absl::IsFailedPrecondition(put)) << put;
    EXPECT_TRUE(absl::IsFailedPrecondition(store.Delete("p0")));
  }
  EXPECT_EQ(ReadAll(path_), damaged);

  SqliteStoreOptions verify;
  verify.verify_on_open = true;
  absl::StatusOr<std::unique_ptr<SqliteStore>> checked =
      SqliteStore::Open(path_, verify);
  EXPECT_TRUE(absl::IsDataLoss(checked.status())) << checked.status();
  EXPECT_EQ(ReadAll(path_), damaged);
}

TEST_F(StoreTest, TruncatedDatabaseIsRefusedAtOpen) {
  {
    auto store = OpenOrDie();
    for (int i = 0; i < 3; ++i)
      ASSERT_OK(store->Put(
          MakeRecord("p" + std::to_string(i), i, Shape(10, 200, 3))));
  }
  std::string bytes = ReadAll(path_);
  bytes.resize(bytes.size() / 2);
  WriteFile(path_, bytes);
  absl::StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(path_);
  EXPECT_TRUE(absl::IsDataLoss(store.status())) << store.status();
  EXPECT_NE(store.status().message().find("truncated"),
            absl::string_view::npos);
  EXPECT_EQ(ReadAll(path_), bytes);
}

TEST_F(StoreTest, DamagedHeaderIsNotADatabase) {
  { ASSERT_OK(OpenOrDie()->Put(MakeRecord("p", 1))); }
  std::string bytes = ReadAll(path_);
  bytes[3] = 'X';  // "SQLXte format 3"
  WriteFile(path_, bytes);
  EXPECT_TRUE(absl::IsFailedPrecondition(SqliteStore::Open(path_).status()));
  EXPECT_EQ(ReadAll(path_), bytes);
}

// --- Records edited out of range (issue 15 item 9) ---

// An UPDATE that stores MakeRecord("p", 1)'s face table edited by `edit`
// (well formed, its checksum right): a value the blob can hold that the
// record's checks refuse.
// The same for the detection blob.
template <typename EditFn>
std::string DetectionEdit(EditFn&& edit) {
  Detection d = MakeRecord("p", 1).detection;
  edit(d);
  return absl::StrCat("UPDATE parts SET detection = X'",
                      absl::BytesToHexString(EncodeDetectionBlob(d).value()), "'");
}

template <typename EditFn>
std::string FaceTableEdit(EditFn&& edit) {
  FaceTable t = FaceTableOf(MakeRecord("p", 1));
  edit(t);
  return absl::StrCat("UPDATE parts SET face_table = X'",
                      absl::BytesToHexString(EncodeFaceTable(t).value()), "'");
}

// Each edit keeps the database well formed (SQLite finds nothing wrong)
// but puts one value out of the range that later code indexes with.
// Before range-checking, Get handed every one of these out as OK.
TEST_P(PartStoreTest, RecordsEditedOutOfRangeAreDataLoss) {
  const std::string surface = FaceTableEdit([](FaceTable& t) {
    t.faces[2].surface = static_cast<SurfaceType>(99);
  });
  const std::string surface_max = FaceTableEdit([](FaceTable& t) {
    t.faces[0].surface = static_cast<SurfaceType>(255);
  });
  const std::string area = FaceTableEdit([](FaceTable& t) { t.faces[1].area = -3; });
  const std::string adjacency = FaceTableEdit([](FaceTable& t) { t.adjacency = {{0, 99}}; });
  const std::string d[] = {
      DetectionEdit([](Detection& x) { x.symmetries[1].patch_a.faces = {1000}; }),
      DetectionEdit([](Detection& x) { x.symmetries[1].id = 9; }),
      DetectionEdit([](Detection& x) { x.symmetries[0].params.cls = static_cast<IsometryClass>(12); }),
      DetectionEdit([](Detection& x) {
        for (ClassClusters& c : x.classes) c.cls = static_cast<IsometryClass>(7);
      }),
      DetectionEdit([](Detection& x) {
        for (ClassClusters& c : x.classes)
          for (ClusterSummary& k : c.clusters)
            if (k.symmetry >= 0) k.symmetry = 40;
      }),
      DetectionEdit([](Detection& x) {
        for (ClassClusters& c : x.classes)
          for (ClusterSummary& k : c.clusters) k.size = -2;
      }),
      DetectionEdit([](Detection& x) { x.groups[0].type = static_cast<GroupType>(6); }),
      DetectionEdit([](Detection& x) { x.groups[0].order = -4; }),
      DetectionEdit([](Detection& x) {
        for (SymmetryGroup& g : x.groups)
          for (int32_t& m : g.members) m = 77;
      }),
      DetectionEdit([](Detection& x) {
        for (SymmetryGroup& g : x.groups)
          for (int32_t& f : g.faces) f = -5;
      }),
  };
  const Edit edits[] = {
      {surface.c_str(), "surface type 99"},
      {surface_max.c_str(), "surface type 255"},
      {area.c_str(), "face 1 has area -3"},
      {"UPDATE parts SET format = 7", "model format 7"},
      {adjacency.c_str(), "adjacent face 99"},
      {d[0].c_str(), "patch face 1000"},
      {d[1].c_str(), "symmetry 1 has id 9"},
      {d[2].c_str(), "symmetry class 12"},
      {d[3].c_str(), "isometry class 7"},
      {d[4].c_str(), "symmetry 40"},
      {d[5].c_str(), "cluster size -2"},
      {d[6].c_str(), "group type 6"},
      {d[7].c_str(), "group order -4"},
      {d[8].c_str(), "group member symmetry 77"},
      {d[9].c_str(), "group face -5"},
      {"UPDATE parts SET net_points = -1", "net points -1"},
  };
  ExpectEditsAreDataLoss(edits, "part 'p'");
  // The summary, read without the record, checks its own columns.
  { ASSERT_OK(OpenOrDie()->Put(MakeRecord("p", 1))); }
  ASSERT_OK(scratch_.Exec("UPDATE parts SET format = 3, face_count = -1").status());
  auto store = OpenOrDie();
  EXPECT_TRUE(absl::IsDataLoss(store->GetSummary("p").status()));
  EXPECT_TRUE(absl::IsDataLoss(store->List({}).status()));
}

// The blobs of schema v3 and v4, damaged: DataLoss naming the part's key.
TEST_P(PartStoreTest, DamagedCompactBlobsAreDataLoss) {
  const std::string count =
      FaceTableEdit([](FaceTable& t) { t.signature_counts[0] = 7; });
  const std::string dims = FaceTableEdit([](FaceTable& t) {
    for (std::vector<float>& d : t.descriptors) d.push_back(0.0f);
  });
  const Edit edits[] = {
      {"UPDATE parts SET detection = substr(detection, 1, 50)", "detection blob"},
      {"UPDATE parts SET detection = X'02000000' || substr(detection, 5)",
       "detection blob: unknown layout 2"},
      {"UPDATE parts SET signatures = substr(signatures, 1, 100)", "signature blob"},
      {"UPDATE parts SET signatures = X'01000000' || substr(signatures, 5)", "unknown layout 1"},
      {count.c_str(), "its row says 7"},
      {dims.c_str(), "face descriptors of dimension 5, its row says 4"},
      {"UPDATE parts SET face_table = substr(face_table, 1, 60)", "face table blob"},
      {"UPDATE parts SET face_table = X'02000000' || substr(face_table, 5)",
       "face table blob: unknown layout 2"},
  };
  ExpectEditsAreDataLoss(edits, "part key");
  // The adjacency in its column of schema v3 and in the face table.
  const Edit both[] = {{"UPDATE parts SET adjacency = X'0000000001000000'",
                        "adjacency stored both in its column and in the face table"}};
  ExpectEditsAreDataLoss(both, "part 'p'");
}

// A part stored as rows by schema version 3 (PostgreSQL 1-2), with values
// that are not floats, reads back exactly on either backend, and stored
// again it takes the blobs and leaves no rows.
TEST_P(PartStoreTest, PartsStoredAsRowsReadBackAsStored) {
  PartRecord old = MakeRecord("p", 11);
  old.model.faces[2].area += 1e-9;
  old.model.faces[3].bbox.max.x() += 1e-9;
  old.descriptors.per_face[0][1] += 1e-4f;
  old.detection.symmetries[1].transform.translation.z() += 1e-9;
  old.detection.groups[0].axis_point.x() += 1e-9;
  ASSERT_OK(OpenOrDie()->Put(old));
  const int64_t key = OpenOrDie()->GetSummary("p").value().key;
  ASSERT_OK(scratch_.WithConnection([&](SqlConnection& db) -> absl::Status {
    ISODEX_RETURN_IF_ERROR(testing::InsertFaceRows(db, old, key));
    ISODEX_RETURN_IF_ERROR(testing::InsertDetectionRows(db, old.detection, key, true));
    std::unique_ptr<SqlStatement> up =
        db.PrepareRows("UPDATE parts SET face_table = NULL, detection = NULL, adjacency = ?, "
                       "face_descriptor_hash = ? WHERE id = ?").value();
    ISODEX_RETURN_IF_ERROR(up->BindBlob(1, EncodeAdjacency(old.model.adjacency)));
    ISODEX_RETURN_IF_ERROR(up->BindInt(
        2, static_cast<int64_t>(StampOf(FaceDescriptorChunk(0, old.descriptors)).hash)));
    ISODEX_RETURN_IF_ERROR(up->BindInt(3, key));
    return up->Run();
  }));
  auto store = OpenOrDie();
  const PartRecord got = store->Get("p").value();
  ExpectRecordEq(old, got);
  EXPECT_EQ(store->ReadVectorChunk(VectorKind::kFaceDescriptor, key).value().values,
            FaceDescriptorChunk(key, old.descriptors).values);
  ASSERT_OK(store->Put(got));
  PartRecord compact = old;
  QuantiseFaceTable(&compact);
  QuantiseDetection(&compact.detection);
  ExpectRecordEq(compact, store->Get("p").value());
  for (const char* table : {"faces", "isometry_classes", "clusters", "symmetries",
                            "symmetry_groups", "group_members", "group_faces"})
    EXPECT_EQ(scratch_.QueryInt(absl::StrCat("SELECT count(*) FROM ", table)).value(), 0)
        << table;
}

TEST_P(PartStoreTest, PutRefusesWhatGetWouldRefuse) {
  auto store = OpenOrDie();
  PartRecord r = MakeRecord("p", 1);
  r.model.faces[3].surface = static_cast<SurfaceType>(kSurfaceTypeCount);
  EXPECT_TRUE(absl::IsInvalidArgument(store->Put(r)));
  r = MakeRecord("p", 1);
  r.detection.groups[0].members.push_back(50);
  EXPECT_TRUE(absl::IsInvalidArgument(store->Put(r)));
  r = MakeRecord("p", 1);
  r.signatures[0].points[0].k1 = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(absl::IsInvalidArgument(store->Put(r)));
  EXPECT_TRUE(absl::IsNotFound(store->Get("p").status()));
}

// --- PostgreSQL: opening, migrations, connection errors ---

class PgStoreTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_OK(scratch_.status()); }
  absl::Status OpenStatus(bool read_only) {
    PgStoreOptions o;
    o.read_only = read_only;
    return PgStore::Open(scratch_.db(), o).status();
  }
  // The rows of schema_version (an UPDATE that changes nothing counts them).
  int64_t AppliedVersions() {
    return scratch_.Exec("UPDATE schema_version SET description = description").value();
  }
  ScratchStore scratch_{StoreBackend::kPostgres, "pg-store-test"};
};

TEST_F(PgStoreTest, OpenCreatesTheSchemaAndRecordsEachVersion) {
  EXPECT_TRUE(absl::IsNotFound(OpenStatus(/*read_only=*/true))) << OpenStatus(true);
  ASSERT_OK(OpenStatus(false));
  EXPECT_EQ(AppliedVersions(), kPgSchemaVersion);
  ASSERT_OK(OpenStatus(false));  // nothing left to apply
  EXPECT_EQ(AppliedVersions(), kPgSchemaVersion);
  ASSERT_OK(OpenStatus(true));
}

TEST_F(PgStoreTest, ConcurrentFirstOpensApplyEachMigrationOnce) {
  std::vector<absl::Status> results(4);
  std::vector<std::thread> threads;
  for (absl::Status& r : results)
    threads.emplace_back([&] { r = PgStore::Open(scratch_.db()).status(); });
  for (std::thread& t : threads) t.join();
  for (const absl::Status& r : results) EXPECT_OK(r);
  EXPECT_EQ(AppliedVersions(), kPgSchemaVersion);
}

TEST_F(PgStoreTest, RefusesNewerSchemaAndLeavesItUntouched) {
  ASSERT_OK(OpenStatus(false));
  ASSERT_OK(scratch_.Exec("INSERT INTO schema_version (version, description) "
                          "VALUES (99, 'from the future')").status());
  for (bool read_only : {false, true}) {
    const absl::Status s = OpenStatus(read_only);
    EXPECT_TRUE(absl::IsFailedPrecondition(s)) << s;
    EXPECT_NE(s.message().find("newer"), absl::string_view::npos) << s;
  }
  EXPECT_EQ(AppliedVersions(), kPgSchemaVersion + 1);
}

TEST_F(PgStoreTest, RefusesTablesOfAnotherApplication) {
  ASSERT_OK(scratch_.Exec("CREATE TABLE parts (x INTEGER)").status());
  const absl::Status s = OpenStatus(false);
  EXPECT_TRUE(absl::IsFailedPrecondition(s)) << s;
  EXPECT_NE(s.message().find("not an isodex store"), absl::string_view::npos) << s;
}

TEST_F(PgStoreTest, ReadOnlyStoreRefusesWrites) {
  { ASSERT_OK(PgStore::Open(scratch_.db()).value()->Put(MakeRecord("p", 1))); }
  PgStoreOptions o;
  o.read_only = true;
  auto store = PgStore::Open(scratch_.db(), o).value();
  ExpectRecordEq(MakeRecord("p", 1), store->Get("p").value());
  EXPECT_TRUE(absl::IsFailedPrecondition(store->Put(MakeRecord("q", 2))));
  EXPECT_TRUE(absl::IsFailedPrecondition(store->Delete("p")));
  EXPECT_EQ(*store->Count(), 1);
}

TEST_F(PgStoreTest, ConnectionErrorsNameTheDatabaseWithoutItsPassword) {
  const absl::Status unreachable =
      PgStore::Open("postgresql://isodex:s3cret@/db?host=/nonexistent-socket-dir").status();
  EXPECT_TRUE(absl::IsUnavailable(unreachable)) << unreachable;
  EXPECT_EQ(unreachable.message().find("s3cret"), absl::string_view::npos) << unreachable;
  EXPECT_NE(unreachable.message().find("postgresql://isodex:***@/db"), absl::string_view::npos)
      << unreachable;
  const absl::Status bad = PgStore::Open("postgresql://[::1").status();
  EXPECT_TRUE(absl::IsInvalidArgument(bad)) << bad;
  const std::string base = testing::TestClusterUri().value();
  const std::string no_db = std::regex_replace(base, std::regex("/isodex\\?"), "/no_such_db?");
  const absl::Status missing = PgStore::Open(no_db).status();
  EXPECT_TRUE(absl::IsNotFound(missing)) << missing;
  EXPECT_NE(missing.message().find("no_such_db"), absl::string_view::npos) << missing;
}

TEST(OpenPartStoreTest, PicksTheBackendByTheShapeOfTheName) {
  EXPECT_TRUE(IsPostgresUri("postgresql://u@h/db"));
  EXPECT_TRUE(IsPostgresUri("postgres:///db?host=/tmp"));
  EXPECT_FALSE(IsPostgresUri("parts.db"));
  EXPECT_FALSE(IsPostgresUri("./postgresql://x"));
  EXPECT_EQ(StoreDisplayName("postgresql://u:pw@h/db?password=pw2&sslmode=require"),
            "postgresql://u:***@h/db?password=***&sslmode=require");
  EXPECT_EQ(StoreDisplayName("/data/parts.db"), "/data/parts.db");
}

}  // namespace
}  // namespace isodex
