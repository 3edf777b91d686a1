#include "tests/util/png_reader.h"

#include "tests/util/files.h"

#include <zlib.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"

namespace isodex::testing {
namespace {

uint32_t Be32(const std::string& s, size_t at) {
  return (static_cast<uint32_t>(static_cast<uint8_t>(s[at])) << 24) |
         (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 1])) << 16) |
         (static_cast<uint32_t>(static_cast<uint8_t>(s[at + 2])) << 8) |
         static_cast<uint32_t>(static_cast<uint8_t>(s[at + 3]));
}

int Paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

}  // namespace

absl::StatusOr<Image> DecodePng(const std::string& s) {
  static const char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (s.size() < 8 || std::memcmp(s.data(), kSignature, 8) != 0)
    return absl::InvalidArgumentError("not a PNG (bad signature)");
  size_t at = 8;
  int width = 0, height = 0, depth = 0, color = -1, interlace = 0;
  std::string idat;
  while (at + 8 <= s.size()) {
    const uint32_t length = Be32(s, at);
    const std::string type = s.substr(at + 4, 4);
    if (at + 12 + static_cast<size_t>(length) > s.size())
      return absl::InvalidArgumentError("truncated PNG chunk " + type);
    const std::string data = s.substr(at + 8, length);
    if (type == "IHDR") {
      if (length < 13) return absl::InvalidArgumentError("short IHDR");
      width = static_cast<int>(Be32(data, 0));
      height = static_cast<int>(Be32(data, 4));
      depth = static_cast<uint8_t>(data[8]);
      color = static_cast<uint8_t>(data[9]);
      interlace = static_cast<uint8_t>(data[12]);
    } else if (type == "IDAT") {
      idat += data;
    } else if (type == "IEND") {
      break;
    }
    at += 12 + length;
  }
  if (width <= 0 || height <= 0) return absl::InvalidArgumentError("PNG without IHDR");
  if (depth != 8 || interlace != 0)
    return absl::UnimplementedError(absl::StrCat("PNG depth ", depth, " interlace ", interlace));
  int channels = 0;
  switch (color) {
    case 0: channels = 1; break;
    case 2: channels = 3; break;
    case 4: channels = 2; break;
    case 6: channels = 4; break;
    default: return absl::UnimplementedError(absl::StrCat("PNG colour type ", color));
  }
  const size_t stride = static_cast<size_t>(width) * channels;
  std::vector<uint8_t> raw((stride + 1) * height);
  uLongf raw_size = raw.size();
  if (uncompress(raw.data(), &raw_size, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) !=
          Z_OK ||
      raw_size != raw.size())
    return absl::InvalidArgumentError("PNG image data does not inflate to its size");
  std::vector<uint8_t> pixels(stride * height);
  for (int y = 0; y < height; ++y) {
    const uint8_t filter = raw[y * (stride + 1)];
    const uint8_t* in = &raw[y * (stride + 1) + 1];
    uint8_t* out = &pixels[y * stride];
    const uint8_t* up = y > 0 ? &pixels[(y - 1) * stride] : nullptr;
    for (size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<size_t>(channels) ? out[i - channels] : 0;
      const int b = up ? up[i] : 0;
      const int c = up && i >= static_cast<size_t>(channels) ? up[i - channels] : 0;
      int v = in[i];
      switch (filter) {
        case 0: break;
        case 1: v += a; break;
        case 2: v += b; break;
        case 3: v += (a + b) / 2; break;
        case 4: v += Paeth(a, b, c); break;
        default: return absl::InvalidArgumentError("bad PNG filter");
      }
      out[i] = static_cast<uint8_t>(v);
    }
  }
  Image image;
  image.width = width;
  image.height = height;
  image.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (size_t p = 0; p < static_cast<size_t>(width) * height; ++p)
    for (int k = 0; k < 3; ++k)
      image.rgb[3 * p + k] = pixels[p * channels + (channels >= 3 ? k : 0)];
  return image;
}

absl::StatusOr<Image> ReadPng(const std::string& path) {
  absl::StatusOr<std::string> bytes = ReadFile(path);
  if (!bytes.ok()) return bytes.status();
  return DecodePng(*bytes);
}

}  // namespace isodex::testing
