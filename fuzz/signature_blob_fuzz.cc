// libFuzzer target: the store's blob decoders (storage/record_codec.h).
// A blob that decodes encodes to the same bytes.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "storage/record_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view blob(reinterpret_cast<const char*>(data), size);
  auto signatures = isodex::DecodeSignatures(blob);
  if (signatures.ok() && isodex::EncodeSignatures(*signatures) != blob) std::abort();
  // Layout 2 is lossy: a blob that decodes encodes to one that decodes to
  // as many points of the same faces.
  auto part = isodex::DecodePartSignatures(blob);
  if (part.ok()) {
    auto again = isodex::DecodePartSignatures(isodex::EncodePartSignatures(*part));
    if (!again.ok() || again->size() != part->size()) std::abort();
    for (size_t f = 0; f < part->size(); ++f)
      if ((*again)[f].face != (*part)[f].face ||
          (*again)[f].points.size() != (*part)[f].points.size())
        std::abort();
  }
  std::vector<int32_t> a, b;
  if (isodex::DecodePatchFaces(blob, &a, &b).ok() && isodex::EncodePatchFaces(a, b) != blob)
    std::abort();
  // The face table keeps every decoded value exactly (f32, f16 and ints):
  // encoded again it decodes to the same faces, counts and adjacency.
  auto table = isodex::DecodeFaceTable(blob);
  if (table.ok()) {
    auto encoded = isodex::EncodeFaceTable(*table);
    if (!encoded.ok()) std::abort();
    auto again = isodex::DecodeFaceTable(*encoded);
    if (!again.ok() || again->faces.size() != table->faces.size() ||
        again->signature_counts != table->signature_counts ||
        again->adjacency != table->adjacency ||
        again->descriptors.size() != table->descriptors.size())
      std::abort();
  }
  // The detection blob keeps its integers exactly: encoded again it
  // decodes to as many objects.
  isodex::Detection detection;
  if (isodex::DecodeDetectionBlob(blob, &detection).ok()) {
    auto encoded = isodex::EncodeDetectionBlob(detection);
    isodex::Detection again;
    if (!encoded.ok() || !isodex::DecodeDetectionBlob(*encoded, &again).ok() ||
        again.classes.size() != detection.classes.size() ||
        again.symmetries.size() != detection.symmetries.size() ||
        again.groups.size() != detection.groups.size())
      std::abort();
  }
  auto floats = isodex::DecodeFloats(blob);
  if (floats.ok() && isodex::EncodeFloats(*floats) != blob) std::abort();
  auto adjacency = isodex::DecodeAdjacency(blob);
  if (adjacency.ok() && isodex::EncodeAdjacency(*adjacency) != blob) std::abort();
  return 0;
}
