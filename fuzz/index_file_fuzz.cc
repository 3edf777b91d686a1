// libFuzzer target: the index file loader (storage/vector_index.h,
// VectorIndex::Parse). The checksums are made right before parsing (an
// attacker can compute FNV too), so the fuzzer reaches every table check;
// the dimension and tag are those of the file. A file that loads answers
// a query.
#include <cstdint>
#include <string>
#include <vector>

#include "storage/checksum.h"
#include "storage/little_endian.h"
#include "storage/vector_index.h"
#include "storage/vector_rows.h"

namespace {

void PutU64At(uint64_t v, char* p) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<char>(v >> (8 * i));
}

// Writes the source, payload and header checksums the loader expects.
void FixChecksums(std::string& b) {
  using isodex::kIndexFileHeaderBytes;
  if (b.size() < kIndexFileHeaderBytes) return;
  const uint64_t available = b.size() - kIndexFileHeaderBytes;
  const uint64_t chunks = std::min<uint64_t>(isodex::le::GetU64(b.data() + 24), available / 24);
  std::vector<isodex::ChunkStamp> stamps;
  for (uint64_t i = 0; i < chunks; ++i) {
    const char* e = b.data() + kIndexFileHeaderBytes + 24 * i;
    stamps.push_back({static_cast<int64_t>(isodex::le::GetU64(e)), isodex::le::GetU64(e + 8),
                      static_cast<int64_t>(isodex::le::GetU64(e + 16))});
  }
  PutU64At(isodex::SourceChecksum(stamps), b.data() + 32);
  PutU64At(isodex::Fnv1a64Of(b.data() + kIndexFileHeaderBytes, available), b.data() + 48);
  PutU64At(isodex::Fnv1a64Of(b.data(), 56), b.data() + 56);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  FixChecksums(bytes);
  int32_t dims = 3;
  uint64_t tag = 0;
  if (bytes.size() >= isodex::kIndexFileHeaderBytes) {
    dims = static_cast<int32_t>(isodex::le::GetU32(bytes.data() + 12) % 64);
    tag = isodex::le::GetU64(bytes.data() + 40);
  }
  absl::StatusOr<isodex::VectorIndex> index = isodex::VectorIndex::Parse(bytes, "fuzz", dims, tag);
  if (index.ok() && index->dims() > 0) {
    const std::vector<float> query(static_cast<size_t>(index->dims()), 0.5f);
    (void)index->Knn(query, 3);
  }
  return 0;
}
