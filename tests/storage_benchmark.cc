// Storage costs: Put/Get of a typical part (100 faces, 30k signatures, 20
// symmetries) with the database bytes per face, and the signature index
// over 100,000 stored signatures: full rebuild from SQLite, load from its
// file, in-memory tree build, and the incremental update after one Put.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "storage/sqlite_store.h"
#include "storage/stored_index.h"
#include "storage/vector_index.h"
#include "tests/util/files.h"
#include "tests/util/storage_fixtures.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using ::isodex::testing::MakeRecord;
using ::isodex::testing::Shape;

// 100 faces with 300 points each except face 1: 29,700 signatures.
const testing::RecordShape kTypical = Shape(100, 300, 20);
// 101 faces, 100 of them with 250 points: 4 parts hold 100,000 signatures
// (90,000 non-umbilic index rows).
const testing::RecordShape kIndexed = Shape(101, 250, 20);
constexpr int kIndexedParts = 4;

uintmax_t SizeOr0(const fs::path& p) {
  std::error_code ec;
  const uintmax_t n = fs::file_size(p, ec);
  return ec ? 0 : n;
}

void BM_PutTypicalPart(benchmark::State& state) {
  const fs::path dir = testing::MakeTempDir("bench-put");
  const std::string db = (dir / "parts.db").string();
  int64_t parts = 0;
  {
    auto store = SqliteStore::Open(db).value();
    PartRecord record = MakeRecord("part", 1, kTypical);
    for (auto _ : state) {
      state.PauseTiming();
      record.part_id = "part-" + std::to_string(parts++);
      state.ResumeTiming();
      absl::Status s = store->Put(record);
      if (!s.ok()) state.SkipWithError(std::string(s.message()).c_str());
    }
  }
  // Closed: the WAL is checkpointed into the database file.
  const double bytes = static_cast<double>(SizeOr0(db) + SizeOr0(db + "-wal"));
  state.counters["db_bytes_per_face"] =
      bytes / static_cast<double>(parts * kTypical.faces);
  state.counters["db_bytes_per_signature"] =
      bytes / static_cast<double>(parts * 99 * kTypical.points_per_face);
  state.counters["signatures_per_part"] = 99 * kTypical.points_per_face;
  fs::remove_all(dir);
}
BENCHMARK(BM_PutTypicalPart)->Unit(benchmark::kMillisecond);

void BM_GetTypicalPart(benchmark::State& state) {
  const fs::path dir = testing::MakeTempDir("bench-get");
  const std::string db = (dir / "parts.db").string();
  {
    auto store = SqliteStore::Open(db).value();
    (void)store->Put(MakeRecord("part", 1, kTypical));
    for (auto _ : state) {
      absl::StatusOr<PartRecord> r = store->Get("part");
      if (!r.ok()) state.SkipWithError("get failed");
      benchmark::DoNotOptimize(r);
    }
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_GetTypicalPart)->Unit(benchmark::kMillisecond);

// A store holding 100,000 signatures, shared by the index benchmarks.
struct IndexedStore {
  fs::path dir = testing::MakeTempDir("bench-index");
  std::string db = (dir / "parts.db").string();
  std::unique_ptr<SqliteStore> store;
  IndexedStore() {
    store = SqliteStore::Open(db).value();
    for (int i = 0; i < kIndexedParts; ++i)
      (void)store->Put(MakeRecord("part-" + std::to_string(i), i, kIndexed));
  }
  ~IndexedStore() {
    store.reset();
    fs::remove_all(dir);
  }
};

IndexedStore& Indexed() {
  static IndexedStore s;  // removed at exit
  return s;
}

void BM_RebuildSignatureIndexFromStore(benchmark::State& state) {
  IndexedStore& s = Indexed();
  const std::string path = IndexPathFor(s.db, VectorKind::kSignature);
  int64_t rows = 0;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove(path);
    state.ResumeTiming();
    absl::StatusOr<OpenedIndex> opened =
        OpenStoredIndex(*s.store, VectorKind::kSignature, path);
    if (!opened.ok() || opened->report.action != IndexOpenAction::kRebuilt)
      state.SkipWithError("rebuild failed");
    else
      rows = opened->index.size();
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["file_bytes"] = static_cast<double>(SizeOr0(path));
}
BENCHMARK(BM_RebuildSignatureIndexFromStore)->Unit(benchmark::kMillisecond);

void BM_LoadSignatureIndexFromFile(benchmark::State& state) {
  IndexedStore& s = Indexed();
  const std::string path = IndexPathFor(s.db, VectorKind::kSignature);
  (void)OpenStoredIndex(*s.store, VectorKind::kSignature, path);
  for (auto _ : state) {
    absl::StatusOr<OpenedIndex> opened =
        OpenStoredIndex(*s.store, VectorKind::kSignature, path);
    if (!opened.ok() || opened->report.action != IndexOpenAction::kLoaded)
      state.SkipWithError("load failed");
  }
}
BENCHMARK(BM_LoadSignatureIndexFromFile)->Unit(benchmark::kMillisecond);

void BM_BuildSignatureTreeInMemory(benchmark::State& state) {
  IndexedStore& s = Indexed();
  std::vector<VectorChunk> chunks;
  const std::vector<ChunkStamp> stamps =
      s.store->ListVectorChunks(VectorKind::kSignature).value();
  for (const ChunkStamp& c : stamps)
    chunks.push_back(
        s.store->ReadVectorChunk(VectorKind::kSignature, c.key).value());
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<VectorChunk> copy = chunks;
    state.ResumeTiming();
    VectorIndex index(kSignatureDims, VectorFeatureTag(VectorKind::kSignature));
    if (!index.AddChunks(std::move(copy)).ok()) state.SkipWithError("build");
    benchmark::DoNotOptimize(index.size());
  }
}
BENCHMARK(BM_BuildSignatureTreeInMemory)->Unit(benchmark::kMillisecond);

void BM_SyncIndexAfterOnePut(benchmark::State& state) {
  IndexedStore& s = Indexed();
  const std::string path = IndexPathFor(s.db, VectorKind::kSignature);
  OpenedIndex opened = std::move(
      OpenStoredIndex(*s.store, VectorKind::kSignature, path).value());
  // A part of 5,130 index rows, about 5% of the index.
  const PartRecord extra = MakeRecord("extra", 77, Shape(20, 300, 5));
  for (auto _ : state) {
    state.PauseTiming();
    (void)s.store->Put(extra);  // replaces: a new key each time
    state.ResumeTiming();
    absl::StatusOr<StoredIndexReport> report =
        SyncIndex(*s.store, VectorKind::kSignature, opened.index);
    if (!report.ok() || report->action != IndexOpenAction::kUpdated)
      state.SkipWithError("sync failed");
  }
  state.counters["rows"] = static_cast<double>(opened.index.size());
  (void)s.store->Delete("extra");
}
BENCHMARK(BM_SyncIndexAfterOnePut)->Unit(benchmark::kMillisecond);

void BM_SignatureKnn(benchmark::State& state) {
  IndexedStore& s = Indexed();
  OpenedIndex opened =
      std::move(OpenStoredIndex(*s.store, VectorKind::kSignature,
                                IndexPathFor(s.db, VectorKind::kSignature))
                    .value());
  float q[2] = {0.0f, 0.0f};
  int i = 0;
  for (auto _ : state) {
    q[0] = static_cast<float>(i % 100) * 0.05f;
    q[1] = -q[0];
    ++i;
    benchmark::DoNotOptimize(opened.index.Knn(q, 20));
  }
}
BENCHMARK(BM_SignatureKnn)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace isodex

BENCHMARK_MAIN();
