// The inputs that once crashed or hung a fuzz target (tests/data/fuzz/
// TARGET/, fuzz/README.md), replayed through the code under test in the
// ordinary build, so that each stays fixed where clang is missing too.
// Each must be refused with DataLoss or InvalidArgument, quickly.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "indexer/model_precheck.h"
#include "indexer/record_wire.h"
#include "storage/record_codec.h"
#include "storage/vector_index.h"
#include "tests/util/files.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Inputs(const std::string& target) {
  std::vector<std::string> out;
  const fs::path dir = fs::path(ISODEX_SOURCE_DIR) / "tests/data/fuzz" / target;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file()) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

bool Refused(const absl::Status& s) { return absl::IsDataLoss(s) || absl::IsInvalidArgument(s); }

TEST(FuzzInputsTest, IndexFiles) {
  const std::vector<std::string> inputs = Inputs("index_file_fuzz");
  ASSERT_FALSE(inputs.empty());
  for (const std::string& path : inputs) {
    const std::string bytes = testing::ReadAll(path);
    const uint32_t dims = bytes.size() >= 16 ? static_cast<uint8_t>(bytes[12]) : 3;
    const absl::Status s =
        VectorIndex::Parse(bytes, path, static_cast<int32_t>(dims), 0x1234).status();
    EXPECT_TRUE(Refused(s)) << path << ": " << s;
  }
}

TEST(FuzzInputsTest, ModelPrechecks) {
  const std::vector<std::string> inputs = Inputs("model_precheck_fuzz");
  ASSERT_FALSE(inputs.empty());
  for (const std::string& path : inputs) {
    const std::string bytes = testing::ReadAll(path);
    ASSERT_FALSE(bytes.empty()) << path;
    const ModelFormat format = bytes[0] % 2 == 0 ? ModelFormat::kBrep : ModelFormat::kStep;
    const absl::Status s = PrecheckModelBytes(std::string_view(bytes).substr(1), format, path);
    EXPECT_TRUE(Refused(s)) << path << ": " << s;
  }
}

TEST(FuzzInputsTest, WireAndBlobs) {
  for (const std::string& path : Inputs("record_wire_fuzz")) {
    const std::string bytes = testing::ReadAll(path);
    EXPECT_TRUE(Refused(DecodeRecordWire(bytes).status())) << path;
  }
  for (const std::string& path : Inputs("signature_blob_fuzz")) {
    const std::string bytes = testing::ReadAll(path);
    EXPECT_TRUE(Refused(DecodeSignatures(bytes).status())) << path;
    EXPECT_TRUE(Refused(DecodePartSignatures(bytes).status())) << path;
  }
}

}  // namespace
}  // namespace isodex
