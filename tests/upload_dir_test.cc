// The server's upload directory (query/upload_dir.h), attacked as a local
// user would: it is private, its files are private and new, a planted
// symlink is never written through, and only dead servers' directories
// are cleaned.
#include "query/upload_dir.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "tests/util/files.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;
using testing::ReadAll;
using testing::TempDir;
using testing::WriteFile;

mode_t Mode(const std::string& path) {
  struct stat st;
  return ::lstat(path.c_str(), &st) == 0 ? (st.st_mode & 07777) : 0;
}

// A pid that no process has.
pid_t DeadPid() {
  for (pid_t pid = 4000000; pid > 1000; --pid)
    if (::kill(pid, 0) != 0 && errno == ESRCH) return pid;
  return 0;
}

TEST(UploadDirTest, PrivateDirectoryAndFilesRemovedAfterUse) {
  TempDir root("upload-root");
  std::string dir_path;
  {
    auto dir = UploadDir::Create(root.path());
    ASSERT_TRUE(dir.ok()) << dir.status();
    dir_path = (*dir)->path();
    const std::string name = fs::path(dir_path).filename().string();
    EXPECT_EQ(name.rfind(absl::StrCat("isodex-serve-", ::getpid(), "-"), 0), 0u) << name;
    EXPECT_EQ(name.size(), absl::StrCat("isodex-serve-", ::getpid(), "-XXXXXX").size());
    EXPECT_EQ(Mode(dir_path), 0700u);
    std::string file_path;
    {
      auto file = (*dir)->Write("model bytes", ".step");
      ASSERT_TRUE(file.ok()) << file.status();
      file_path = file->path();
      EXPECT_EQ(fs::path(file_path).parent_path().string(), dir_path);
      EXPECT_EQ(fs::path(file_path).extension().string(), ".step");
      EXPECT_EQ(Mode(file_path), 0600u);
      EXPECT_EQ(ReadAll(file_path), "model bytes");
    }
    EXPECT_FALSE(fs::exists(file_path)) << "removed when the call ends";
  }
  EXPECT_FALSE(fs::exists(dir_path)) << "removed with the server";
}

TEST(UploadDirTest, APlantedSymlinkIsNeverWrittenThrough) {
  TempDir root("upload-root");
  auto dir = UploadDir::Create(root.path());
  ASSERT_TRUE(dir.ok()) << dir.status();
  const std::string victim = root / "victim";
  WriteFile(victim, "precious");
  for (int i = 0; i < 5; ++i)
    fs::create_symlink(victim, absl::StrCat((*dir)->path(), "/upload-", i, ".brep"));
  auto file = (*dir)->Write("attacker-chosen bytes", ".brep");
  ASSERT_TRUE(file.ok()) << file.status();
  EXPECT_EQ(file->path(), (*dir)->path() + "/upload-5.brep");
  EXPECT_EQ(ReadAll(victim), "precious");
  EXPECT_EQ(ReadAll(file->path()), "attacker-chosen bytes");
}

TEST(UploadDirTest, OnlyDeadServersDirectoriesAreRemoved) {
  TempDir root("upload-root");
  const pid_t dead = DeadPid();
  ASSERT_GT(dead, 0);
  const std::string dead_new = root / absl::StrCat("isodex-serve-", dead, "-a1b2c3");
  const std::string dead_old = root / absl::StrCat("isodex-serve-", dead);  // older servers
  const std::string alive = root / absl::StrCat("isodex-serve-", ::getppid(), "-d4e5f6");
  const std::string other = root / "isodex-serve-notapid";
  for (const std::string& d : {dead_new, dead_old, alive, other}) {
    fs::create_directories(d);
    WriteFile(d + "/upload-0.step", "left over");
  }
  // A dead server's name on a symlink: the link goes, never its target.
  const std::string target = root / "target";
  fs::create_directories(target);
  WriteFile(target + "/keep", "x");
  fs::create_symlink(target, root / absl::StrCat("isodex-serve-", dead, "-link00"));

  auto dir = UploadDir::Create(root.path());
  ASSERT_TRUE(dir.ok()) << dir.status();
  EXPECT_FALSE(fs::exists(dead_new));
  EXPECT_FALSE(fs::exists(dead_old));
  EXPECT_TRUE(fs::exists(alive + "/upload-0.step"));
  EXPECT_TRUE(fs::exists(other + "/upload-0.step"));
  EXPECT_EQ(ReadAll(target + "/keep"), "x");
  EXPECT_EQ(RemoveDeadUploadDirs(root.path()), 0);
}

}  // namespace
}  // namespace isodex
