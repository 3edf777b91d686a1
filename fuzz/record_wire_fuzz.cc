// libFuzzer target: the worker's record and mesh wire decoders
// (indexer/record_wire.h). A record that decodes encodes to the same bytes.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "indexer/record_wire.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<isodex::PartRecord> record = isodex::DecodeRecordWire(bytes);
  if (record.ok() && isodex::EncodeRecordWire(*record) != bytes) std::abort();
  if (size > 0) {
    absl::StatusOr<isodex::ModelMesh> mesh = isodex::DecodeMeshWire(bytes.substr(1), data[0]);
    if (mesh.ok() && isodex::EncodeMeshWire(*mesh) != bytes.substr(1)) std::abort();
  }
  return 0;
}
