#include "storage/vector_index.h"

#include "storage/little_endian.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <flann/flann.hpp>
#include <limits>
#include <map>
#include <utility>

#include "absl/strings/str_cat.h"
#include "storage/checksum.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// FLANN's exact single k-d tree. (Its randomized KDTreeIndex, which can
// grow incrementally, is not exact even with unlimited checks: its bound
// adds up per-split distances along a path, over-estimating when a
// dimension is split twice, and prunes true neighbours in low dimensions.)
using Tree = flann::KDTreeSingleIndex<flann::L2<float>>;

// --- Little-endian encoding of the file ---

using le::GetF32;
using le::GetU32;
using le::GetU64;
using le::PutF32;
using le::PutU32;
using le::PutU64;

constexpr size_t kChunkEntryBytes = 24;  // key, hash, rows

// Unique temporary names within the process; the pid separates processes.
std::atomic<uint64_t> temp_counter{0};

}  // namespace

// Two exact trees: `main` over the rows present at the last full build
// (rows of chunks removed since are masked), `delta` over the rows added
// since, rebuilt on every change (it is small). Queries search both and
// merge. A full build folds everything into main when delta and masked
// rows together exceed rebuild_fraction of main.
struct VectorIndex::Impl {
  struct Chunk {
    ChunkStamp stamp;
    std::vector<int64_t> ids;
    std::vector<float> own;         // the values while in delta
    const float* values = nullptr;  // rows * dims: own, or inside main
    bool in_main = false;
    size_t first = 0;  // main: FLANN index of its first row
  };
  struct Part {
    std::vector<float> values;     // rows * dims, what the tree points into
    std::vector<int64_t> row_ids;  // FLANN index -> row id
    std::unique_ptr<Tree> tree;
  };

  int32_t dims;
  uint64_t tag;
  VectorIndexOptions options;
  std::map<int64_t, Chunk> chunks;
  Part main, delta;
  int64_t live_rows = 0;
  int64_t masked_rows = 0;  // removed rows still in main
  int64_t delta_rows = 0;

  Impl(int32_t d, uint64_t t, const VectorIndexOptions& o)
      : dims(d), tag(t), options(o) {}

  static absl::Status BuildTree(Part& part, int32_t dims) {
    part.tree.reset();
    if (part.row_ids.empty()) return absl::OkStatus();
    try {
      flann::Matrix<float> data(part.values.data(), part.row_ids.size(),
                                static_cast<size_t>(dims));
      // No reordering: the tree points into part.values, no second copy.
      auto t = std::make_unique<Tree>(
          data, flann::KDTreeSingleIndexParams(10, /*reorder=*/false));
      t->buildIndex();
      part.tree = std::move(t);
    } catch (const std::exception& e) {
      return absl::InternalError(absl::StrCat("flann build: ", e.what()));
    }
    return absl::OkStatus();
  }

  // Everything into main.
  absl::Status RebuildAll() {
    Part fresh;
    fresh.values.reserve(static_cast<size_t>(live_rows) * dims);
    fresh.row_ids.reserve(static_cast<size_t>(live_rows));
    for (auto& [key, c] : chunks) {
      c.first = fresh.row_ids.size();
      fresh.values.insert(fresh.values.end(), c.values,
                          c.values + c.ids.size() * dims);
      fresh.row_ids.insert(fresh.row_ids.end(), c.ids.begin(), c.ids.end());
    }
    for (auto& [key, c] : chunks) {
      c.in_main = true;
      c.values = fresh.values.data() + c.first * dims;
      std::vector<float>().swap(c.own);
    }
    main = std::move(fresh);
    delta = Part();
    masked_rows = 0;
    delta_rows = 0;
    return BuildTree(main, dims);
  }

  absl::Status RebuildDelta() {
    Part fresh;
    for (const auto& [key, c] : chunks) {
      if (c.in_main) continue;
      fresh.values.insert(fresh.values.end(), c.values,
                          c.values + c.ids.size() * dims);
      fresh.row_ids.insert(fresh.row_ids.end(), c.ids.begin(), c.ids.end());
    }
    delta = std::move(fresh);
    delta_rows = static_cast<int64_t>(delta.row_ids.size());
    return BuildTree(delta, dims);
  }

  // After a change: a full build when it pays, else a new delta tree.
  absl::Status Rebalance() {
    if (main.tree == nullptr ||
        static_cast<double>(delta_rows + masked_rows) >
            options.rebuild_fraction * static_cast<double>(main.row_ids.size()))
      return RebuildAll();
    return RebuildDelta();
  }

  absl::Status Validate(const VectorChunk& c, int32_t want_dims) const {
    if (c.dims <= 0)
      return absl::InvalidArgumentError(
          absl::StrCat("chunk ", c.key, " has rows of dimension ", c.dims));
    if (c.dims != want_dims)
      return absl::InvalidArgumentError(
          absl::StrCat("chunk ", c.key, " has dimension ", c.dims,
                       ", the index ", want_dims));
    if (c.values.size() != c.ids.size() * static_cast<size_t>(c.dims))
      return absl::InvalidArgumentError(
          absl::StrCat("chunk ", c.key, ": ", c.values.size(), " values for ",
                       c.ids.size(), " rows of dimension ", c.dims));
    for (size_t i = 0; i < c.ids.size(); ++i) {
      if (RowKey(c.ids[i]) != c.key || (i > 0 && c.ids[i] <= c.ids[i - 1]))
        return absl::InvalidArgumentError(
            absl::StrCat("chunk ", c.key, ": row id ", c.ids[i],
                         " not of the chunk or not increasing"));
    }
    return absl::OkStatus();
  }

  absl::Status CheckQuery(absl::Span<const float> query) const {
    if (static_cast<int64_t>(query.size()) != dims)
      return absl::InvalidArgumentError(absl::StrCat(
          "query of dimension ", query.size(), " for an index of ", dims));
    return absl::OkStatus();
  }

  // Searches one part, appending (row id, squared distance) pairs.
  static absl::Status Search(const Part& part, absl::Span<const float> query,
                             int32_t knn, float radius2, int32_t max_results,
                             float eps,
                             std::vector<std::pair<int64_t, float>>* out) {
    if (part.tree == nullptr || part.tree->size() == 0) return absl::OkStatus();
    std::vector<std::vector<size_t>> found;
    std::vector<std::vector<float>> dists;
    try {
      flann::Matrix<float> q(const_cast<float*>(query.data()), 1, query.size());
      // eps > 0: a branch is searched only when its squared distance
      // times (1 + eps) is within the current k-th squared distance.
      flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, eps, true);
      if (knn > 0) {
        part.tree->knnSearch(
            q, found, dists,
            std::min<size_t>(static_cast<size_t>(knn), part.tree->size()),
            params);
      } else {
        if (max_results > 0) params.max_neighbors = max_results;
        part.tree->radiusSearch(q, found, dists, radius2, params);
      }
    } catch (const std::exception& e) {
      return absl::InternalError(absl::StrCat("flann search: ", e.what()));
    }
    for (size_t i = 0; i < found[0].size(); ++i) {
      if (found[0][i] >= part.row_ids.size())
        return absl::InternalError("flann returned an unknown point");
      out->push_back({part.row_ids[found[0][i]], dists[0][i]});
    }
    return absl::OkStatus();
  }

  absl::StatusOr<std::vector<Neighbor>> Query(absl::Span<const float> query,
                                              int32_t knn, float radius,
                                              int32_t max_results,
                                              float eps) const {
    std::vector<std::pair<int64_t, float>> hits;
    // FLANN's L2 is squared; nudge the bound up so that rows exactly at
    // `radius` are kept, then filter exactly below.
    const float radius2 =
        std::nextafter(radius * radius, std::numeric_limits<float>::max());
    ISODEX_RETURN_IF_ERROR(
        Search(main, query, knn, radius2, max_results, eps, &hits));
    ISODEX_RETURN_IF_ERROR(
        Search(delta, query, knn, radius2, max_results, eps, &hits));
    std::vector<Neighbor> out;
    out.reserve(hits.size());
    for (const auto& [id, d2] : hits) {
      const float d = std::sqrt(d2);
      if (knn == 0 && d > radius) continue;
      out.push_back({id, d});
    }
    std::sort(out.begin(), out.end(), [](const Neighbor& a, const Neighbor& b) {
      return a.distance != b.distance ? a.distance < b.distance : a.id < b.id;
    });
    const size_t limit =
        knn > 0 ? static_cast<size_t>(knn)
                : (max_results > 0 ? static_cast<size_t>(max_results) : 0);
    if (limit > 0 && out.size() > limit) out.resize(limit);
    return out;
  }
};

VectorIndex::VectorIndex(int32_t dims, uint64_t feature_tag,
                         const VectorIndexOptions& options)
    : impl_(std::make_unique<Impl>(dims, feature_tag, options)) {}
VectorIndex::VectorIndex(VectorIndex&& other) noexcept = default;
VectorIndex& VectorIndex::operator=(VectorIndex&& other) noexcept = default;
VectorIndex::~VectorIndex() = default;

int32_t VectorIndex::dims() const { return impl_->dims; }
uint64_t VectorIndex::feature_tag() const { return impl_->tag; }
int64_t VectorIndex::size() const { return impl_->live_rows; }
int64_t VectorIndex::chunk_count() const {
  return static_cast<int64_t>(impl_->chunks.size());
}
bool VectorIndex::HasChunk(int64_t key) const {
  return impl_->chunks.count(key) > 0;
}

std::vector<ChunkStamp> VectorIndex::Stamps() const {
  std::vector<ChunkStamp> stamps;
  stamps.reserve(impl_->chunks.size());
  for (const auto& [key, c] : impl_->chunks) stamps.push_back(c.stamp);
  return stamps;
}

uint64_t VectorIndex::SourceChecksum() const {
  return isodex::SourceChecksum(Stamps());
}

absl::StatusOr<VectorChunk> VectorIndex::GetChunk(int64_t key) const {
  auto it = impl_->chunks.find(key);
  if (it == impl_->chunks.end())
    return absl::NotFoundError(absl::StrCat("no chunk ", key, " in index"));
  VectorChunk c;
  c.key = key;
  c.dims = impl_->dims;
  c.ids = it->second.ids;
  c.values.assign(it->second.values,
                  it->second.values + c.ids.size() * impl_->dims);
  return c;
}

absl::Status VectorIndex::AddChunks(std::vector<VectorChunk> chunks) {
  Impl& m = *impl_;
  // Validate everything first so that an error adds nothing.
  int32_t dims = m.dims;
  std::vector<int64_t> keys;
  for (const VectorChunk& c : chunks) {
    if (c.ids.empty()) continue;
    if (dims == 0) dims = c.dims;
    ISODEX_RETURN_IF_ERROR(m.Validate(c, dims));
    if (m.chunks.count(c.key))
      return absl::AlreadyExistsError(
          absl::StrCat("chunk ", c.key, " already in the index"));
    keys.push_back(c.key);
  }
  std::sort(keys.begin(), keys.end());
  if (std::adjacent_find(keys.begin(), keys.end()) != keys.end())
    return absl::AlreadyExistsError("chunk added twice");
  if (keys.empty()) return absl::OkStatus();
  m.dims = dims;
  for (VectorChunk& c : chunks) {
    if (c.ids.empty()) continue;
    Impl::Chunk chunk;
    chunk.stamp = StampOf(c);
    chunk.ids = std::move(c.ids);
    chunk.own = std::move(c.values);
    m.live_rows += static_cast<int64_t>(chunk.ids.size());
    m.delta_rows += static_cast<int64_t>(chunk.ids.size());
    Impl::Chunk& placed =
        m.chunks.emplace(c.key, std::move(chunk)).first->second;
    placed.values = placed.own.data();  // after the move: own's buffer
  }
  return m.Rebalance();
}

absl::Status VectorIndex::AddChunk(VectorChunk chunk) {
  std::vector<VectorChunk> one;
  one.push_back(std::move(chunk));
  return AddChunks(std::move(one));
}

absl::Status VectorIndex::RemoveChunk(int64_t key) {
  Impl& m = *impl_;
  auto it = m.chunks.find(key);
  if (it == m.chunks.end())
    return absl::NotFoundError(absl::StrCat("no chunk ", key, " in index"));
  const Impl::Chunk& c = it->second;
  const int64_t rows = static_cast<int64_t>(c.ids.size());
  if (c.in_main) {
    try {
      for (int64_t i = 0; i < rows; ++i)
        m.main.tree->removePoint(c.first + static_cast<size_t>(i));
    } catch (const std::exception& e) {
      return absl::InternalError(absl::StrCat("flann remove: ", e.what()));
    }
    m.masked_rows += rows;
  } else {
    m.delta_rows -= rows;
  }
  m.chunks.erase(it);
  m.live_rows -= rows;
  return m.Rebalance();
}

absl::Status VectorIndex::Rebuild() { return impl_->RebuildAll(); }

absl::StatusOr<std::vector<Neighbor>> VectorIndex::Knn(
    absl::Span<const float> query, int32_t k, float eps) const {
  ISODEX_RETURN_IF_ERROR(impl_->CheckQuery(query));
  if (k < 0) return absl::InvalidArgumentError("k must be >= 0");
  if (!(eps >= 0.0f) || !std::isfinite(eps))
    return absl::InvalidArgumentError("eps must be finite and >= 0");
  if (k == 0) return std::vector<Neighbor>();
  return impl_->Query(query, k, 0.0f, 0, eps);
}

absl::StatusOr<std::vector<Neighbor>> VectorIndex::Radius(
    absl::Span<const float> query, float radius, int32_t max_results) const {
  ISODEX_RETURN_IF_ERROR(impl_->CheckQuery(query));
  if (!(radius >= 0.0f))
    return absl::InvalidArgumentError("radius must be >= 0");
  return impl_->Query(query, 0, radius, max_results, 0.0f);
}

// --- File format ---

absl::Status VectorIndex::Save(const std::string& path) const {
  const Impl& m = *impl_;
  std::string payload;
  payload.reserve(m.chunks.size() * kChunkEntryBytes +
                  static_cast<size_t>(m.live_rows) * (4 + 4 * m.dims));
  for (const auto& [key, c] : m.chunks) {
    PutU64(static_cast<uint64_t>(c.stamp.key), &payload);
    PutU64(c.stamp.hash, &payload);
    PutU64(static_cast<uint64_t>(c.stamp.rows), &payload);
  }
  for (const auto& [key, c] : m.chunks)
    for (int64_t id : c.ids) PutU32(RowLocal(id), &payload);
  for (const auto& [key, c] : m.chunks) {
    const size_t n = c.ids.size() * static_cast<size_t>(m.dims);
    for (size_t i = 0; i < n; ++i) PutF32(c.values[i], &payload);
  }
  std::string header(kIndexFileMagic, sizeof kIndexFileMagic);
  PutU32(kIndexFileVersion, &header);
  PutU32(static_cast<uint32_t>(m.dims), &header);
  PutU64(static_cast<uint64_t>(m.live_rows), &header);
  PutU64(m.chunks.size(), &header);
  PutU64(SourceChecksum(), &header);
  PutU64(m.tag, &header);
  PutU64(Fnv1a64Of(payload.data(), payload.size()), &header);
  PutU64(Fnv1a64Of(header.data(), header.size()), &header);

  const std::string temp =
      absl::StrCat(path, ".tmp.", getpid(), ".", temp_counter++);
  std::FILE* f = std::fopen(temp.c_str(), "wb");
  if (f == nullptr)
    return absl::UnavailableError(absl::StrCat("cannot write index file ", temp,
                                               ": ", std::strerror(errno)));
  bool ok =
      std::fwrite(header.data(), 1, header.size(), f) == header.size() &&
      std::fwrite(payload.data(), 1, payload.size(), f) == payload.size() &&
      std::fflush(f) == 0 && fsync(fileno(f)) == 0;
  ok = (std::fclose(f) == 0) && ok;
  std::error_code ec;
  if (ok) std::filesystem::rename(temp, path, ec);
  if (!ok || ec) {
    std::filesystem::remove(temp, ec);
    return absl::UnavailableError(
        absl::StrCat("cannot write index file ", path));
  }
  return absl::OkStatus();
}

absl::StatusOr<VectorIndex> VectorIndex::Load(
    const std::string& path, int32_t dims, uint64_t feature_tag,
    const VectorIndexOptions& options) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return absl::NotFoundError(absl::StrCat("no index file ", path));
  std::string bytes;
  {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (f == nullptr)
      return absl::UnavailableError(
          absl::StrCat("cannot read index file ", path));
    char buffer[1 << 16];
    size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0)
      bytes.append(buffer, n);
    const bool failed = std::ferror(f) != 0;
    std::fclose(f);
    if (failed)
      return absl::UnavailableError(
          absl::StrCat("cannot read index file ", path));
  }
  return Parse(bytes, path, dims, feature_tag, options);
}

absl::StatusOr<VectorIndex> VectorIndex::Parse(
    std::string_view bytes, const std::string& path, int32_t dims,
    uint64_t feature_tag, const VectorIndexOptions& options) {
  auto corrupt = [&](std::string_view why) {
    return absl::DataLossError(
        absl::StrCat("index file ", path, ": ", Sv(why)));
  };
  if (bytes.size() < kIndexFileHeaderBytes)
    return corrupt(absl::StrCat("truncated (", bytes.size(), " bytes)"));
  const char* h = bytes.data();
  if (std::memcmp(h, kIndexFileMagic, sizeof kIndexFileMagic) != 0)
    return corrupt("bad magic");
  if (GetU64(h + 56) != Fnv1a64Of(h, 56)) return corrupt("header checksum");
  const uint32_t version = GetU32(h + 8);
  const uint32_t file_dims = GetU32(h + 12);
  const uint64_t count = GetU64(h + 16);
  const uint64_t chunk_count = GetU64(h + 24);
  const uint64_t source_checksum = GetU64(h + 32);
  const uint64_t tag = GetU64(h + 40);
  const uint64_t payload_checksum = GetU64(h + 48);
  if (version != kIndexFileVersion)
    return absl::FailedPreconditionError(
        absl::StrCat("index file ", path, ": format version ", version,
                     ", expected ", kIndexFileVersion));
  if (static_cast<int64_t>(file_dims) != dims || tag != feature_tag)
    return absl::FailedPreconditionError(absl::StrCat(
        "index file ", path, ": built for other vectors (dimension ", file_dims,
        ", tag ", tag, ")"));
  // Bound the counts by the file size before multiplying.
  const char* p = h + kIndexFileHeaderBytes;
  const uint64_t available = bytes.size() - kIndexFileHeaderBytes;
  const uint64_t row_bytes = 4 + 4 * uint64_t{file_dims};
  if (chunk_count > available / kChunkEntryBytes || count > available / row_bytes ||
      chunk_count * kChunkEntryBytes + count * row_bytes != available)
    return corrupt(absl::StrCat("size ", bytes.size(), " does not match ",
                                chunk_count, " chunks and ", count, " rows"));
  if (Fnv1a64Of(p, available) != payload_checksum)
    return corrupt("payload checksum");

  std::vector<VectorChunk> chunks(chunk_count);
  std::vector<ChunkStamp> stamps(chunk_count);
  uint64_t total = 0;
  for (uint64_t i = 0; i < chunk_count; ++i) {
    const char* e = p + i * kChunkEntryBytes;
    stamps[i] = {static_cast<int64_t>(GetU64(e)), GetU64(e + 8),
                 static_cast<int64_t>(GetU64(e + 16))};
    if (stamps[i].rows <= 0 || stamps[i].key <= 0 || stamps[i].key > kMaxPartKey ||
        (i > 0 && stamps[i].key <= stamps[i - 1].key))
      return corrupt("bad chunk table");
    // Each chunk within the rows left: the sum cannot wrap past 2^64 and
    // come back to `count`, so every chunk below is inside the file.
    if (static_cast<uint64_t>(stamps[i].rows) > count - total)
      return corrupt(absl::StrCat("chunk ", stamps[i].key, " claims ",
                                  stamps[i].rows, " rows, more than the ",
                                  count - total, " left"));
    total += static_cast<uint64_t>(stamps[i].rows);
  }
  if (total != count) return corrupt("chunk rows do not add up");
  if (isodex::SourceChecksum(stamps) != source_checksum)
    return corrupt("source checksum");
  const char* locals = p + chunk_count * kChunkEntryBytes;
  const char* values = locals + count * 4;
  uint64_t row = 0;
  for (uint64_t i = 0; i < chunk_count; ++i) {
    VectorChunk& c = chunks[i];
    c.key = stamps[i].key;
    c.dims = static_cast<int32_t>(file_dims);
    const uint64_t n = static_cast<uint64_t>(stamps[i].rows);
    c.ids.resize(n);
    c.values.resize(n * file_dims);
    for (uint64_t r = 0; r < n; ++r)
      c.ids[r] = MakeRowId(c.key, GetU32(locals + 4 * (row + r)));
    const char* v0 = values + 4 * row * file_dims;
    for (uint64_t v = 0; v < n * file_dims; ++v) c.values[v] = GetF32(v0 + 4 * v);
    row += n;
    if (ChunkHash(c) != stamps[i].hash)
      return corrupt(
          absl::StrCat("rows of chunk ", c.key, " do not match their hash"));
  }
  VectorIndex index(dims, feature_tag, options);
  absl::Status status = index.AddChunks(std::move(chunks));
  if (!status.ok()) return corrupt(std::string(status.message()));
  return index;
}

}  // namespace isodex
