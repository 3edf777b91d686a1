// Tests of VectorIndex (exact k-NN and radius search against brute force,
// incremental add/remove, the index file format and its damage detection)
// and of OpenStoredIndex/SyncIndex against a SqliteStore (missing,
// truncated, bit-flipped, foreign and stale files are rebuilt or updated).
#include "storage/vector_index.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "storage/checksum.h"
#include "storage/sqlite_store.h"
#include "storage/stored_index.h"
#include "storage/vector_rows.h"
#include "tests/util/files.h"
#include "tests/util/storage_fixtures.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using ::isodex::testing::MakeRecord;
using ::isodex::testing::ReadAll;
using ::isodex::testing::Shape;
using ::isodex::testing::WriteFile;

constexpr uint64_t kTag = 0x1234;

VectorChunk RandomChunk(int64_t key, int32_t rows, int32_t dims,
                        uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  VectorChunk c;
  c.key = key;
  c.dims = dims;
  for (int32_t r = 0; r < rows; ++r) {
    c.ids.push_back(MakeRowId(key, static_cast<uint32_t>(3 * r + 1)));
    for (int32_t d = 0; d < dims; ++d) c.values.push_back(u(rng));
  }
  return c;
}

// All (id, distance) of `chunks` to q, nearest first, ties by id.
std::vector<Neighbor> BruteForce(const std::vector<VectorChunk>& chunks,
                                 const std::vector<float>& q) {
  std::vector<Neighbor> all;
  for (const VectorChunk& c : chunks) {
    for (size_t r = 0; r < c.ids.size(); ++r) {
      float d2 = 0.0f;
      for (int32_t d = 0; d < c.dims; ++d) {
        const float diff = c.values[r * c.dims + d] - q[d];
        d2 += diff * diff;
      }
      all.push_back({c.ids[r], std::sqrt(d2)});
    }
  }
  std::sort(all.begin(), all.end(), [](const Neighbor& a, const Neighbor& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.id < b.id;
  });
  return all;
}

void ExpectSameNeighbors(const std::vector<Neighbor>& got,
                         const std::vector<Neighbor>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].id, want[i].id) << i;
    EXPECT_NEAR(got[i].distance, want[i].distance, 1e-5f) << i;
  }
}

std::vector<float> Query(int32_t dims, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> q;
  for (int32_t d = 0; d < dims; ++d) q.push_back(u(rng));
  return q;
}

// Every query of a few random points: k-NN for several k, and radius.
void ExpectMatchesBruteForce(const VectorIndex& index,
                             const std::vector<VectorChunk>& live) {
  for (uint64_t s = 0; s < 20; ++s) {
    const std::vector<float> q = Query(index.dims(), 1000 + s);
    const std::vector<Neighbor> all = BruteForce(live, q);
    for (int32_t k : {1, 5, 40}) {
      std::vector<Neighbor> want(all.begin(),
                                 all.begin() + std::min<size_t>(k, all.size()));
      absl::StatusOr<std::vector<Neighbor>> got = index.Knn(q, k);
      ASSERT_TRUE(got.ok()) << got.status();
      ExpectSameNeighbors(*got, want);
    }
    const float radius = 0.4f;
    std::vector<Neighbor> want;
    for (const Neighbor& n : all)
      if (n.distance <= radius) want.push_back(n);
    absl::StatusOr<std::vector<Neighbor>> got = index.Radius(q, radius);
    ASSERT_TRUE(got.ok()) << got.status();
    ExpectSameNeighbors(*got, want);
  }
}

// --- VectorIndex in memory ---

TEST(VectorIndexTest, ExactSearchMatchesBruteForce) {
  std::vector<VectorChunk> chunks;
  for (int64_t key = 1; key <= 4; ++key)
    chunks.push_back(RandomChunk(key, 150, 3, key));
  VectorIndex index(3, kTag);
  ASSERT_TRUE(index.AddChunks(chunks).ok());
  EXPECT_EQ(index.size(), 600);
  EXPECT_EQ(index.chunk_count(), 4);
  ExpectMatchesBruteForce(index, chunks);
  // More neighbours than rows: all rows.
  EXPECT_EQ(index.Knn(Query(3, 1), 1000).value().size(), 600u);
  // max_results keeps the nearest.
  const std::vector<float> q = Query(3, 2);
  std::vector<Neighbor> all = BruteForce(chunks, q);
  all.resize(3);
  ExpectSameNeighbors(index.Radius(q, 10.0f, 3).value(), all);
}

// With eps > 0 the search is approximate within its bound: the i-th row
// returned lies within sqrt(1 + eps) of the true i-th distance, in 22
// dimensions (a face descriptor's) where the bound prunes. It visits fewer
// rows, so some answers differ from the exact ones (else the bound would
// not be doing anything), and eps 0 is exact. Negative or non-finite eps
// is refused.
// Rows near a 3-dimensional subspace of 22 (descriptors are far from
// uniform: on uniform rows in 22 dimensions every distance is about the
// same and no branch is ever pruned, exactly or not).
VectorChunk LowRankChunk(int64_t key, int32_t rows, uint64_t seed) {
  std::mt19937_64 basis_rng(99), rng(seed);
  std::normal_distribution<float> g(0.0f, 1.0f);
  float basis[3][22];
  for (auto& b : basis)
    for (float& x : b) x = g(basis_rng);
  VectorChunk c;
  c.key = key;
  c.dims = 22;
  for (int32_t r = 0; r < rows; ++r) {
    c.ids.push_back(MakeRowId(key, static_cast<uint32_t>(r + 1)));
    const float z[3] = {g(rng), g(rng), g(rng)};
    for (int32_t d = 0; d < 22; ++d)
      c.values.push_back(z[0] * basis[0][d] + z[1] * basis[1][d] + z[2] * basis[2][d] +
                         0.05f * g(rng));
  }
  return c;
}

TEST(VectorIndexTest, ApproximateSearchKeepsItsBound) {
  std::vector<VectorChunk> chunks;
  for (int64_t key = 1; key <= 8; ++key) chunks.push_back(LowRankChunk(key, 2500, key));
  VectorIndex index(22, kTag);
  ASSERT_TRUE(index.AddChunks(chunks).ok());
  // Some rows added after the main build: the delta tree is searched too.
  ASSERT_TRUE(index.AddChunk(LowRankChunk(9, 300, 9)).ok());
  chunks.push_back(LowRankChunk(9, 300, 9));
  const float eps = 3.0f;
  int differing = 0;
  for (uint64_t s = 0; s < 30; ++s) {
    const std::vector<float> q = LowRankChunk(100, 1, 500 + s).values;
    const std::vector<Neighbor> all = BruteForce(chunks, q);
    for (int32_t k : {1, 20, 200}) {
      const std::vector<Neighbor> got = index.Knn(q, k, eps).value();
      ASSERT_EQ(got.size(), static_cast<size_t>(k));
      for (size_t i = 0; i < got.size(); ++i) {
        ASSERT_LE(got[i].distance, std::sqrt(1.0f + eps) * all[i].distance * (1 + 1e-5f))
            << "query " << s << " k " << k << " rank " << i;
        if (i > 0) {
          ASSERT_GE(got[i].distance, got[i - 1].distance);
        }
      }
      for (size_t i = 0; i < got.size(); ++i) differing += got[i].id != all[i].id ? 1 : 0;
      ExpectSameNeighbors(index.Knn(q, k, 0.0f).value(),
                          std::vector<Neighbor>(all.begin(), all.begin() + k));
    }
  }
  EXPECT_GT(differing, 0);
  for (float bad : {-0.5f, std::numeric_limits<float>::infinity(),
                    std::numeric_limits<float>::quiet_NaN()})
    EXPECT_EQ(index.Knn(Query(22, 1), 5, bad).status().code(),
              absl::StatusCode::kInvalidArgument);
}

TEST(VectorIndexTest, IncrementalAddAndRemoveStayExact) {
  // rebuild_fraction 10: every change after the first build is applied to
  // the existing tree; 0: every change rebuilds. Both must be exact.
  for (double fraction : {10.0, 0.0}) {
    SCOPED_TRACE(fraction);
    VectorIndexOptions options;
    options.rebuild_fraction = fraction;
    VectorIndex index(2, kTag, options);
    std::vector<VectorChunk> live;
    for (int64_t key = 1; key <= 6; ++key) {
      VectorChunk c =
          RandomChunk(key, 40 + 10 * static_cast<int32_t>(key), 2, key * 7);
      live.push_back(c);
      ASSERT_TRUE(index.AddChunk(c).ok());
      ExpectMatchesBruteForce(index, live);
    }
    for (int64_t key : {3, 1, 6}) {
      ASSERT_TRUE(index.RemoveChunk(key).ok());
      live.erase(
          std::find_if(live.begin(), live.end(),
                       [&](const VectorChunk& c) { return c.key == key; }));
      EXPECT_FALSE(index.HasChunk(key));
      ExpectMatchesBruteForce(index, live);
    }
    // A removed key can come back (a re-read part).
    live.push_back(RandomChunk(3, 25, 2, 99));
    ASSERT_TRUE(index.AddChunk(live.back()).ok());
    ExpectMatchesBruteForce(index, live);
    ASSERT_TRUE(index.Rebuild().ok());
    ExpectMatchesBruteForce(index, live);
    int64_t rows = 0;
    for (const VectorChunk& c : live) rows += c.rows();
    EXPECT_EQ(index.size(), rows);
  }
}

TEST(VectorIndexTest, RejectsBadInputWithoutChangingAnything) {
  VectorIndex index(3, kTag);
  ASSERT_TRUE(index.AddChunk(RandomChunk(1, 10, 3, 1)).ok());
  EXPECT_TRUE(absl::IsAlreadyExists(index.AddChunk(RandomChunk(1, 5, 3, 2))));
  EXPECT_TRUE(absl::IsInvalidArgument(index.AddChunk(RandomChunk(2, 5, 4, 2))));
  VectorChunk wrong_key = RandomChunk(3, 5, 3, 3);
  wrong_key.ids[2] = MakeRowId(4, 0);
  EXPECT_TRUE(absl::IsInvalidArgument(index.AddChunk(wrong_key)));
  VectorChunk short_values = RandomChunk(5, 5, 3, 3);
  short_values.values.pop_back();
  EXPECT_TRUE(absl::IsInvalidArgument(index.AddChunk(short_values)));
  // A batch with one bad chunk adds none of it.
  EXPECT_TRUE(absl::IsInvalidArgument(
      index.AddChunks({RandomChunk(6, 5, 3, 6), short_values})));
  EXPECT_FALSE(index.HasChunk(6));
  EXPECT_TRUE(absl::IsNotFound(index.RemoveChunk(7)));
  EXPECT_TRUE(absl::IsInvalidArgument(index.Knn(Query(2, 1), 3).status()));
  EXPECT_TRUE(
      absl::IsInvalidArgument(index.Radius(Query(3, 1), -1.0f).status()));
  EXPECT_EQ(index.size(), 10);
  EXPECT_EQ(index.chunk_count(), 1);
}

TEST(VectorIndexTest, DimensionZeroAdoptsTheFirstChunk) {
  VectorIndex index(0, kTag);
  EXPECT_TRUE(index.Knn({}, 3).value().empty());
  ASSERT_TRUE(index.AddChunk(RandomChunk(1, 10, 5, 1)).ok());
  EXPECT_EQ(index.dims(), 5);
  EXPECT_EQ(index.Knn(Query(5, 1), 3).value().size(), 3u);
}

// --- Index files ---

class IndexFileTest : public ::testing::Test {
 protected:
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  const testing::TempDir tmp_{"index-test"};  // removed after the test
  const fs::path dir_ = tmp_.path();
};

TEST_F(IndexFileTest, SaveLoadRoundTrip) {
  std::vector<VectorChunk> chunks = {RandomChunk(2, 30, 3, 1),
                                     RandomChunk(5, 7, 3, 2),
                                     RandomChunk(9, 64, 3, 3)};
  VectorIndex index(3, kTag);
  ASSERT_TRUE(index.AddChunks(chunks).ok());
  const std::string path = Path("a.idx");
  ASSERT_TRUE(index.Save(path).ok());
  // Header, chunk table, per row its local id and f32 values.
  EXPECT_EQ(fs::file_size(path), kIndexFileHeaderBytes + 3 * 24 + 101 * (4 + 3 * 4));
  const std::string bytes = ReadAll(path);
  EXPECT_EQ(bytes.substr(0, 8), "ISDXIDX1");
  absl::StatusOr<VectorIndex> loaded = VectorIndex::Load(path, 3, kTag);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->Stamps(), index.Stamps());
  EXPECT_EQ(loaded->SourceChecksum(), index.SourceChecksum());
  for (const VectorChunk& c : chunks) {
    const VectorChunk got = loaded->GetChunk(c.key).value();
    EXPECT_EQ(got.ids, c.ids);
    EXPECT_EQ(got.values, c.values);
  }
  ExpectMatchesBruteForce(*loaded, chunks);
  // No temporary file is left behind.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);

  VectorIndex empty(3, kTag);
  ASSERT_TRUE(empty.Save(Path("empty.idx")).ok());
  absl::StatusOr<VectorIndex> empty_loaded =
      VectorIndex::Load(Path("empty.idx"), 3, kTag);
  ASSERT_TRUE(empty_loaded.ok()) << empty_loaded.status();
  EXPECT_EQ(empty_loaded->size(), 0);
}

TEST_F(IndexFileTest, EveryTruncationAndEveryBitFlipIsDetected) {
  VectorIndex index(3, kTag);
  ASSERT_TRUE(
      index.AddChunks({RandomChunk(1, 6, 3, 1), RandomChunk(4, 3, 3, 2)}).ok());
  const std::string path = Path("a.idx");
  ASSERT_TRUE(index.Save(path).ok());
  const std::string good = ReadAll(path);
  ASSERT_TRUE(VectorIndex::Load(path, 3, kTag).ok());
  const std::string damaged = Path("damaged.idx");
  for (size_t size = 0; size < good.size(); ++size) {
    WriteFile(damaged, good.substr(0, size));
    absl::Status s = VectorIndex::Load(damaged, 3, kTag).status();
    EXPECT_TRUE(absl::IsDataLoss(s)) << size << ": " << s;
  }
  WriteFile(damaged, good + "x");  // oversized
  EXPECT_TRUE(absl::IsDataLoss(VectorIndex::Load(damaged, 3, kTag).status()));
  // One flip per byte, the bit position cycling (every byte and every bit
  // position is hit; all 8 bits of every byte would take 8x the file writes
  // for no new code path).
  for (size_t byte = 0; byte < good.size(); ++byte) {
    const int bit = static_cast<int>(byte % 8);
    std::string flipped = good;
    flipped[byte] = static_cast<char>(flipped[byte] ^ (1 << bit));
    WriteFile(damaged, flipped);
    absl::Status s = VectorIndex::Load(damaged, 3, kTag).status();
    EXPECT_TRUE(absl::IsDataLoss(s)) << byte << "." << bit << ": " << s;
  }
}

TEST_F(IndexFileTest, ForeignFilesAreRefusedBeforeUse) {
  VectorIndex index(3, kTag);
  ASSERT_TRUE(index.AddChunk(RandomChunk(1, 6, 3, 1)).ok());
  const std::string path = Path("a.idx");
  ASSERT_TRUE(index.Save(path).ok());
  EXPECT_TRUE(
      absl::IsNotFound(VectorIndex::Load(Path("none"), 3, kTag).status()));
  EXPECT_TRUE(
      absl::IsFailedPrecondition(VectorIndex::Load(path, 4, kTag).status()));
  EXPECT_TRUE(absl::IsFailedPrecondition(
      VectorIndex::Load(path, 3, kTag + 1).status()));
  // A well-formed file of another format version (header checksum redone).
  std::string bytes = ReadAll(path);
  bytes[8] = 1;  // the format of schema v3's stores
  const uint64_t h = Fnv1a64Of(bytes.data(), 56);
  for (int i = 0; i < 8; ++i) bytes[56 + i] = static_cast<char>(h >> (8 * i));
  WriteFile(path, bytes);
  absl::Status s = VectorIndex::Load(path, 3, kTag).status();
  EXPECT_TRUE(absl::IsFailedPrecondition(s)) << s;
  WriteFile(path, "ISDXIDX0" + bytes.substr(8));
  EXPECT_TRUE(absl::IsDataLoss(VectorIndex::Load(path, 3, kTag).status()));
}

// A well-formed index file (both checksums right) of `dims` whose header
// says `count` rows and whose chunk table holds `rows` (keys 1, 2, ...),
// followed by `payload_rows` rows of zeros.
std::string CraftedIndexFile(int32_t dims, uint64_t count,
                             const std::vector<int64_t>& rows,
                             uint64_t payload_rows) {
  auto put64 = [](uint64_t v, std::string* out) {
    for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>(v >> (8 * i)));
  };
  std::vector<ChunkStamp> stamps;
  std::string payload;
  for (size_t i = 0; i < rows.size(); ++i) {
    stamps.push_back({static_cast<int64_t>(i + 1), 0, rows[i]});
    put64(i + 1, &payload);
    put64(0, &payload);
    put64(static_cast<uint64_t>(rows[i]), &payload);
  }
  payload.append(payload_rows * (4 + 4 * static_cast<uint64_t>(dims)), '\0');
  std::string header(kIndexFileMagic, sizeof kIndexFileMagic);
  const uint32_t words[2] = {kIndexFileVersion, static_cast<uint32_t>(dims)};
  for (uint32_t w : words)
    for (int i = 0; i < 4; ++i) header.push_back(static_cast<char>(w >> (8 * i)));
  put64(count, &header);
  put64(rows.size(), &header);
  put64(SourceChecksum(stamps), &header);
  put64(kTag, &header);
  put64(Fnv1a64Of(payload.data(), payload.size()), &header);
  put64(Fnv1a64Of(header.data(), header.size()), &header);
  return header + payload;
}

// Issue 15 item 4: chunk row counts whose uint64 sum wraps to the header's
// count passed every check, then sized the chunks' vectors from the file
// (abort, or a heap over-read under AddressSanitizer).
TEST_F(IndexFileTest, ChunkRowsWhoseSumWrapsAreDataLoss) {
  const int64_t huge = std::numeric_limits<int64_t>::max();
  // (2^63 - 1) + (2^63 - 1) + 3 = 2^64 + 1: wraps to the one row present.
  const std::string path = Path("wrap.idx");
  WriteFile(path, CraftedIndexFile(3, 1, {huge, huge, 3}, 1));
  absl::Status s = VectorIndex::Load(path, 3, kTag).status();
  EXPECT_TRUE(absl::IsDataLoss(s)) << s;
  EXPECT_NE(s.message().find("rows"), absl::string_view::npos) << s;
  // One chunk alone larger than the rows of the file.
  WriteFile(path, CraftedIndexFile(3, 2, {1, huge}, 2));
  s = VectorIndex::Load(path, 3, kTag).status();
  EXPECT_TRUE(absl::IsDataLoss(s)) << s;
  // The crafted layout itself is right: honest counts load.
  const std::string bytes = CraftedIndexFile(3, 2, {1, 1}, 2);
  absl::Status honest = VectorIndex::Parse(bytes, "honest", 3, kTag).status();
  EXPECT_TRUE(absl::IsDataLoss(honest)) << honest;  // zero row ids: not of their chunk
  EXPECT_NE(honest.message().find("do not match their hash"), absl::string_view::npos)
      << honest;
}

// --- Indexes kept in step with a SqliteStore ---

// Signature rows of a MakeRecord part of Shape(4, 50, 2): faces 0, 2 and 3
// have signatures, 5 of their 50 points are umbilic.
constexpr int64_t kRowsPerPart = 3 * 45;

class StoredIndexTest : public IndexFileTest {
 protected:
  void SetUp() override {
    db_path_ = Path("parts.db");
    store_ = SqliteStore::Open(db_path_).value();
    for (int i = 0; i < 8; ++i) PutPart(i);
    index_path_ = IndexPathFor(db_path_, VectorKind::kSignature);
  }

  void PutPart(int i) {
    ASSERT_TRUE(store_
                    ->Put(MakeRecord("part" + std::to_string(i), 100 + i,
                                     Shape(4, 50, 2)))
                    .ok());
  }

  // The store's current rows of a kind, read directly.
  std::vector<VectorChunk> StoreRows(VectorKind kind) {
    std::vector<VectorChunk> rows;
    const std::vector<ChunkStamp> stamps =
        store_->ListVectorChunks(kind).value();
    for (const ChunkStamp& s : stamps)
      rows.push_back(store_->ReadVectorChunk(kind, s.key).value());
    return rows;
  }

  OpenedIndex OpenIndex(const StoredIndexOptions& o = {}) {
    absl::StatusOr<OpenedIndex> opened =
        OpenStoredIndex(*store_, VectorKind::kSignature, index_path_, o);
    EXPECT_TRUE(opened.ok()) << opened.status();
    return std::move(*opened);
  }

  void ExpectInStep(const VectorIndex& index, VectorKind kind) {
    EXPECT_EQ(index.Stamps(), store_->ListVectorChunks(kind).value());
    ExpectMatchesBruteForce(index, StoreRows(kind));
  }

  std::string db_path_, index_path_;
  std::unique_ptr<SqliteStore> store_;
};

TEST_F(StoredIndexTest, MissingFileIsBuiltThenLoaded) {
  EXPECT_EQ(index_path_, db_path_ + ".signature.idx");
  OpenedIndex first = OpenIndex();
  EXPECT_EQ(first.report.action, IndexOpenAction::kRebuilt);
  EXPECT_NE(first.report.reason.find("no index file"), std::string::npos);
  EXPECT_TRUE(first.report.saved) << first.report.save_status;
  EXPECT_EQ(first.report.added_rows, 8 * kRowsPerPart);
  ExpectInStep(first.index, VectorKind::kSignature);
  const std::string bytes = ReadAll(index_path_);

  OpenedIndex second = OpenIndex();
  EXPECT_EQ(second.report.action, IndexOpenAction::kLoaded);
  EXPECT_TRUE(second.report.reason.empty());
  EXPECT_FALSE(second.report.saved);
  EXPECT_EQ(ReadAll(index_path_), bytes);
  ExpectInStep(second.index, VectorKind::kSignature);
}

TEST_F(StoredIndexTest, TruncatedOrBitFlippedFileIsRebuilt) {
  (void)OpenIndex();
  const std::string good = ReadAll(index_path_);
  const std::vector<std::string> damaged = {
      good.substr(0, good.size() / 2),  // truncated
      good.substr(0, 40),               // inside the header
      [&] {
        std::string b = good;
        b[b.size() - 3] ^= 0x10;
        return b;
      }(),
      [&] {
        std::string b = good;
        b[20] ^= 0x01;
        return b;
      }(),  // count
      [&] {
        std::string b = good;
        b[0] = 'X';
        return b;
      }(),  // magic
  };
  for (size_t i = 0; i < damaged.size(); ++i) {
    SCOPED_TRACE(i);
    WriteFile(index_path_, damaged[i]);
    OpenedIndex opened = OpenIndex();
    EXPECT_EQ(opened.report.action, IndexOpenAction::kRebuilt);
    EXPECT_FALSE(opened.report.reason.empty());
    EXPECT_TRUE(opened.report.saved);
    ExpectInStep(opened.index, VectorKind::kSignature);
    // The rewritten file is the good one again.
    EXPECT_EQ(ReadAll(index_path_), good);
  }
}

TEST_F(StoredIndexTest, StaleFileIsUpdatedWithTheDifferenceOnly) {
  (void)OpenIndex();
  PutPart(8);  // one new part: 1/9 of the rows
  OpenedIndex opened = OpenIndex();
  EXPECT_EQ(opened.report.action, IndexOpenAction::kUpdated);
  EXPECT_EQ(opened.report.added_rows, kRowsPerPart);
  EXPECT_EQ(opened.report.removed_rows, 0);
  EXPECT_TRUE(opened.report.saved);
  ExpectInStep(opened.index, VectorKind::kSignature);

  // A replaced part (new key, new rows) and a deleted one.
  PutPart(3);
  ASSERT_TRUE(store_->Delete("part5").ok());
  StoredIndexOptions o;
  o.rebuild_fraction = 1.0;
  opened = OpenIndex(o);
  EXPECT_EQ(opened.report.action, IndexOpenAction::kUpdated);
  EXPECT_EQ(opened.report.added_rows, kRowsPerPart);
  EXPECT_EQ(opened.report.removed_rows, 2 * kRowsPerPart);
  ExpectInStep(opened.index, VectorKind::kSignature);
  EXPECT_EQ(OpenIndex().report.action, IndexOpenAction::kLoaded);
}

TEST_F(StoredIndexTest, VeryStaleFileIsRebuilt) {
  (void)OpenIndex();
  for (int i = 8; i < 12; ++i) PutPart(i);  // a third of the rows are new
  OpenedIndex opened = OpenIndex();
  EXPECT_EQ(opened.report.action, IndexOpenAction::kRebuilt);
  EXPECT_NE(opened.report.reason.find("stale"), std::string::npos);
  EXPECT_EQ(opened.report.added_rows, 12 * kRowsPerPart);
  ExpectInStep(opened.index, VectorKind::kSignature);
}

TEST_F(StoredIndexTest, FileOfAnotherIndexIsRebuilt) {
  const std::string global_path =
      IndexPathFor(db_path_, VectorKind::kGlobalDescriptor);
  absl::StatusOr<OpenedIndex> global =
      OpenStoredIndex(*store_, VectorKind::kGlobalDescriptor, global_path);
  ASSERT_TRUE(global.ok()) << global.status();
  fs::copy_file(global_path, index_path_);
  OpenedIndex opened = OpenIndex();
  EXPECT_EQ(opened.report.action, IndexOpenAction::kRebuilt);
  EXPECT_NE(opened.report.reason.find("other vectors"), std::string::npos);
  ExpectInStep(opened.index, VectorKind::kSignature);
}

TEST_F(StoredIndexTest, LiveIndexFollowsPutsAndDeletes) {
  OpenedIndex opened = OpenIndex();
  PutPart(20);
  ASSERT_TRUE(store_->Delete("part0").ok());
  absl::StatusOr<StoredIndexReport> report =
      SyncIndex(*store_, VectorKind::kSignature, opened.index);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->action, IndexOpenAction::kUpdated);
  EXPECT_FALSE(report->saved);
  ExpectInStep(opened.index, VectorKind::kSignature);
  // Already in step: nothing to do.
  EXPECT_EQ(
      SyncIndex(*store_, VectorKind::kSignature, opened.index).value().action,
      IndexOpenAction::kLoaded);
}

TEST_F(StoredIndexTest, DescriptorIndexesFindTheirOwnPart) {
  for (VectorKind kind :
       {VectorKind::kGlobalDescriptor, VectorKind::kFaceDescriptor}) {
    SCOPED_TRACE(VectorKindName(kind));
    absl::StatusOr<OpenedIndex> opened =
        OpenStoredIndex(*store_, kind, IndexPathFor(db_path_, kind));
    ASSERT_TRUE(opened.ok()) << opened.status();
    ExpectInStep(opened->index, kind);
    const PartRecord part = store_->Get("part6").value();
    const int64_t key = store_->GetSummary("part6").value().key;
    const std::vector<float>& q = kind == VectorKind::kGlobalDescriptor
                                      ? part.descriptors.global
                                      : part.descriptors.per_face[2];
    const std::vector<Neighbor> nearest = opened->index.Knn(q, 1).value();
    ASSERT_EQ(nearest.size(), 1u);
    EXPECT_EQ(RowKey(nearest[0].id), key);
    EXPECT_EQ(RowLocal(nearest[0].id),
              kind == VectorKind::kGlobalDescriptor ? 0u : 2u);
    EXPECT_EQ(nearest[0].distance, 0.0f);
  }
}

TEST_F(StoredIndexTest, UnwritableFileIsReportedNotFatal) {
  StoredIndexOptions o;
  absl::StatusOr<OpenedIndex> opened = OpenStoredIndex(
      *store_, VectorKind::kSignature, Path("no_such_dir/x.idx"), o);
  ASSERT_TRUE(opened.ok()) << opened.status();
  EXPECT_FALSE(opened->report.saved);
  EXPECT_FALSE(opened->report.save_status.ok());
  ExpectInStep(opened->index, VectorKind::kSignature);
}

TEST(SignatureFeatureTest, AsinhOfCurvatureOverTheFloor) {
  StoredSignature s;
  s.k1 = 0.5f;    // radius 2 mm
  s.k2 = -1e-3f;  // the floor itself
  const auto f = SignatureFeature(s);
  EXPECT_FLOAT_EQ(f[0], static_cast<float>(std::asinh(500.0)));
  EXPECT_FLOAT_EQ(f[1], static_cast<float>(std::asinh(-1.0)));
  EXPECT_NE(VectorFeatureTag(VectorKind::kSignature),
            VectorFeatureTag(VectorKind::kGlobalDescriptor));
}

}  // namespace
}  // namespace isodex
