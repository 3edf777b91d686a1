// WriteFileWhole (storage/file_write.h): a regular file is replaced whole
// with no temporary left, a link keeps being a link, and a FIFO or a
// device is written to, never replaced by a regular file (`isodex detect
// --json /dev/null` run as root once turned /dev/null into one).
#include "storage/file_write.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <string>

#include "tests/util/files.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(FileWriteTest, ReplacesARegularFileWholeAndLeavesNoTemporary) {
  testing::TempDir dir;
  const std::string path = dir / "out.json";
  ASSERT_TRUE(WriteFileWhole(path, "first, and longer\n").ok());
  ASSERT_TRUE(WriteFileWhole(path, "second\n").ok());
  EXPECT_EQ(Slurp(path), "second\n");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) (void)e, ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(FileWriteTest, WritesThroughALinkAndKeepsIt) {
  testing::TempDir dir;
  const std::string real = dir / "real.json";
  const std::string link = dir / "link.json";
  ASSERT_TRUE(WriteFileWhole(real, "old\n").ok());
  fs::create_symlink(real, link);
  ASSERT_TRUE(WriteFileWhole(link, "new\n").ok());
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_EQ(Slurp(real), "new\n");
}

TEST(FileWriteTest, WritesIntoAFifoWithoutReplacingIt) {
  testing::TempDir dir;
  const std::string fifo = dir / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::future<std::string> read = std::async(std::launch::async, [&] { return Slurp(fifo); });
  ASSERT_TRUE(WriteFileWhole(fifo, "through the pipe\n").ok());
  EXPECT_EQ(read.get(), "through the pipe\n");
  EXPECT_TRUE(fs::is_fifo(fs::symlink_status(fifo)));
}

TEST(FileWriteTest, DevNullStaysADevice) {
  ASSERT_TRUE(fs::is_character_file(fs::status("/dev/null")));
  ASSERT_TRUE(WriteFileWhole("/dev/null", "discarded\n").ok());
  EXPECT_TRUE(fs::is_character_file(fs::symlink_status("/dev/null")));
}

TEST(FileWriteTest, RefusesADirectoryAndAMissingFolderNamingThePath) {
  testing::TempDir dir;
  absl::Status s = WriteFileWhole(dir.path(), "x");
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(dir.path()), std::string::npos) << s;
  EXPECT_NE(s.message().find("directory"), std::string::npos) << s;
  const std::string missing = dir / "no/such/out.json";
  s = WriteFileWhole(missing, "x");
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(missing), std::string::npos) << s;
  EXPECT_FALSE(fs::exists(dir / "no"));
}

}  // namespace
}  // namespace isodex
