// 64-bit FNV-1a checksums over little-endian encodings of values, used for
// the stored vector chunks and the index files (docs/schema.md). Not a
// cryptographic hash: it detects accidental damage and staleness only.
#ifndef ISODEX_STORAGE_CHECKSUM_H_
#define ISODEX_STORAGE_CHECKSUM_H_

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace isodex {

class Fnv1a64 {
 public:
  static constexpr uint64_t kOffsetBasis = 0xcbf29ce484222325ull;
  static constexpr uint64_t kPrime = 0x100000001b3ull;

  void Update(const void* data, size_t size);
  void Update(std::string_view bytes) { Update(bytes.data(), bytes.size()); }
  // The value's little-endian bytes (4 or 8), whatever the host order.
  void UpdateU32(uint32_t v);
  void UpdateU64(uint64_t v);
  void UpdateI64(int64_t v) { UpdateU64(static_cast<uint64_t>(v)); }
  // The IEEE-754 bits of v, little-endian.
  void UpdateF32(float v);

  uint64_t value() const { return state_; }

 private:
  uint64_t state_ = kOffsetBasis;
};

// One-shot FNV-1a 64 of a byte range.
uint64_t Fnv1a64Of(const void* data, size_t size);

}  // namespace isodex

#endif  // ISODEX_STORAGE_CHECKSUM_H_
