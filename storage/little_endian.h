// Little-endian encoding of fixed-width numbers into byte strings, shared by
// the signature blobs (record_codec) and the index files (vector_index).
// The formats are described in docs/schema.md.
#ifndef ISODEX_STORAGE_LITTLE_ENDIAN_H_
#define ISODEX_STORAGE_LITTLE_ENDIAN_H_

#include <cstdint>
#include <cstring>
#include <string>

namespace isodex::le {

template <typename U>
inline void PutUnsigned(U v, std::string* out) {
  char b[sizeof(U)];
  for (size_t i = 0; i < sizeof(U); ++i) b[i] = static_cast<char>(v >> (8 * i));
  out->append(b, sizeof(U));
}

template <typename U>
inline U GetUnsigned(const char* p) {
  U v = 0;
  for (size_t i = 0; i < sizeof(U); ++i)
    v |= static_cast<U>(static_cast<unsigned char>(p[i])) << (8 * i);
  return v;
}

inline void PutU32(uint32_t v, std::string* out) { PutUnsigned(v, out); }
inline void PutU64(uint64_t v, std::string* out) { PutUnsigned(v, out); }
inline uint32_t GetU32(const char* p) { return GetUnsigned<uint32_t>(p); }
inline uint64_t GetU64(const char* p) { return GetUnsigned<uint64_t>(p); }

inline void PutF32(float v, std::string* out) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  PutU32(bits, out);
}

inline float GetF32(const char* p) {
  const uint32_t bits = GetU32(p);
  float v;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

}  // namespace isodex::le

#endif  // ISODEX_STORAGE_LITTLE_ENDIAN_H_
