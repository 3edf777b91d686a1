#include "storage/checksum.h"

#include <cstring>

namespace isodex {

void Fnv1a64::Update(const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  uint64_t h = state_;
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= kPrime;
  }
  state_ = h;
}

void Fnv1a64::UpdateU32(uint32_t v) {
  unsigned char b[4];
  for (int i = 0; i < 4; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
  Update(b, 4);
}

void Fnv1a64::UpdateU64(uint64_t v) {
  unsigned char b[8];
  for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
  Update(b, 8);
}

void Fnv1a64::UpdateF32(float v) {
  uint32_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  UpdateU32(bits);
}

uint64_t Fnv1a64Of(const void* data, size_t size) {
  Fnv1a64 h;
  h.Update(data, size);
  return h.value();
}

}  // namespace isodex
