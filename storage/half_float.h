// IEEE-754 binary16 ("half") conversions for the compact encodings of the
// store (face descriptors in the face table blob, vectors in index files,
// docs/schema.md). Pure code; rounding is to nearest, ties to even, as an
// FPU converts; infinities and NaN are kept (a NaN keeps its sign and
// becomes quiet).
#ifndef ISODEX_STORAGE_HALF_FLOAT_H_
#define ISODEX_STORAGE_HALF_FLOAT_H_

#include <cmath>
#include <cstdint>
#include <cstring>

namespace isodex {

// The binary16 nearest `f`: values of magnitude >= 65520 become infinite,
// those below 2^-25 zero (with their sign).
inline uint16_t FloatToHalf(float f) {
  uint32_t x;
  std::memcpy(&x, &f, sizeof x);
  const uint16_t sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
  const uint32_t a = x & 0x7FFFFFFFu;
  if (a >= 0x7F800000u)  // infinity, or NaN made quiet
    return static_cast<uint16_t>(sign | 0x7C00u |
                                 (a > 0x7F800000u ? 0x200u | ((a >> 13) & 0x3FFu) : 0u));
  if (a >= 0x477FF000u) return static_cast<uint16_t>(sign | 0x7C00u);  // >= 65520
  if (a < 0x38800000u) {  // below 2^-14: a subnormal half (or 2^-14 after rounding)
    float m;
    std::memcpy(&m, &a, sizeof m);
    // m * 2^24 < 2^10 is exact; rint rounds half to even in the default mode.
    return static_cast<uint16_t>(sign | static_cast<uint16_t>(std::rint(m * 16777216.0f)));
  }
  uint32_t h = (((a >> 23) - 112u) << 10) | ((a >> 13) & 0x3FFu);  // rebias 127 -> 15
  const uint32_t rest = a & 0x1FFFu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;  // a carry moves the exponent
  return static_cast<uint16_t>(sign | h);
}

inline float HalfToFloat(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  const uint32_t exp = (h >> 10) & 0x1Fu, mant = h & 0x3FFu;
  if (exp == 0) {
    const float v = static_cast<float>(mant) * (1.0f / 16777216.0f);  // exact
    return sign != 0 ? -v : v;
  }
  const uint32_t bits =
      sign | (exp == 31 ? 0x7F800000u | (mant << 13) : ((exp + 112u) << 23) | (mant << 13));
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

// The float the binary16 encoding of `f` reads back as.
inline float RoundToHalf(float f) { return HalfToFloat(FloatToHalf(f)); }

// True when `f` is stored by binary16 without loss (NaN never is: its
// payload may change).
inline bool IsHalfExact(float f) {
  const float r = RoundToHalf(f);
  return r == f && std::signbit(r) == std::signbit(f);
}

}  // namespace isodex

#endif  // ISODEX_STORAGE_HALF_FLOAT_H_
