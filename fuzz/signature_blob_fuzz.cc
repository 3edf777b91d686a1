// libFuzzer target: the store's blob decoders (storage/record_codec.h).
// A blob that decodes encodes to the same bytes.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "storage/record_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view blob(reinterpret_cast<const char*>(data), size);
  auto signatures = isodex::DecodeSignatures(blob);
  if (signatures.ok() && isodex::EncodeSignatures(*signatures) != blob) std::abort();
  auto floats = isodex::DecodeFloats(blob);
  if (floats.ok() && isodex::EncodeFloats(*floats) != blob) std::abort();
  auto adjacency = isodex::DecodeAdjacency(blob);
  if (adjacency.ok() && isodex::EncodeAdjacency(*adjacency) != blob) std::abort();
  return 0;
}
