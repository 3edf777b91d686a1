// A small PNG decoder for the browser test: 8-bit greyscale, RGB, RGBA,
// grey+alpha, non-interlaced (what Chromium's screenshots are), via zlib.
#ifndef ISODEX_TESTS_UTIL_PNG_READER_H_
#define ISODEX_TESTS_UTIL_PNG_READER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace isodex::testing {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3, row-major, top row first
  const uint8_t* Pixel(int x, int y) const { return &rgb[3 * (static_cast<size_t>(y) * width + x)]; }
};

absl::StatusOr<Image> DecodePng(const std::string& bytes);
absl::StatusOr<Image> ReadPng(const std::string& path);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_PNG_READER_H_
