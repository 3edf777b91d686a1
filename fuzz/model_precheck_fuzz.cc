// libFuzzer target: the pre-checks of model files (indexer/model_precheck.h),
// BREP and STEP: the first byte picks the format, the rest is the file.
#include <cstdint>
#include <string_view>

#include "indexer/model_precheck.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const isodex::ModelFormat format =
      data[0] % 2 == 0 ? isodex::ModelFormat::kBrep : isodex::ModelFormat::kStep;
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  (void)isodex::PrecheckModelBytes(bytes, format, "fuzz");
  return 0;
}
