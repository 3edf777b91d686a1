// The server's detector launcher (query/detector_process.h) on its own, in
// a binary that starts no gRPC thread (the launcher must be forked from a
// single-threaded process): giving up on a model kills its worker within a
// second, a queued model that is given up never starts, a launcher that
// dies is reported, and forking from a multi-threaded process is refused.
#include "query/detector_process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "tests/util/files.h"
#include "tests/util/processes.h"
#include "tests/util/wait.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;
using testing::ProcessRuns;
using testing::ReadAll;
using testing::TempDir;
using testing::WaitUntil;

// Work for the tests: writes its pid to PATH.pid, then returns a record
// for a path ending in "ok" and hangs for any other.
absl::StatusOr<PartRecord> PidThenHang(const std::string& path) {
  std::ofstream(path + ".pid") << ::getpid() << "\n";
  if (path.size() >= 2 && path.compare(path.size() - 2, 2, "ok") == 0) {
    PartRecord r;
    r.part_id = path;
    return r;
  }
  while (true) ::pause();
}

// A deadline far enough for a model that must not hang.
std::chrono::system_clock::time_point Soon() {
  return std::chrono::system_clock::now() + std::chrono::seconds(30);
}

WorkerLimits TestLimits() {
  WorkerLimits limits;
  limits.max_file_bytes = -1;  // the work writes its pid file
  return limits;
}

// The pid the worker of `path` wrote, once it has (0 after 30 s).
pid_t WorkerPid(const std::string& path) {
  pid_t pid = 0;
  WaitUntil(
      [&] {
        const std::string text = ReadAll(path + ".pid");
        if (text.empty() || text.back() != '\n') return false;
        pid = static_cast<pid_t>(std::stol(text));
        return true;
      },
      std::chrono::seconds(30));
  return pid;
}

class DetectorProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto d = DetectorProcess::Start(PidThenHang, TestLimits(), 1);
    ASSERT_TRUE(d.ok()) << d.status();
    detector_ = *std::move(d);
  }
  std::string Path(const std::string& name) const { return dir_ / name; }
  TempDir dir_{"detector-process"};
  std::unique_ptr<DetectorProcess> detector_;
};

TEST_F(DetectorProcessTest, DeadlineKillsTheWorkerWithinASecond) {
  const std::string path = Path("slow");
  std::thread finder;
  pid_t worker = 0;
  finder = std::thread([&] { worker = WorkerPid(path); });
  const auto deadline = std::chrono::system_clock::now() + std::chrono::milliseconds(500);
  const absl::StatusOr<PartRecord> r = detector_->Detect(path, deadline, nullptr);
  const auto gave_up = Clock::now();
  finder.join();
  EXPECT_TRUE(absl::IsDeadlineExceeded(r.status())) << r.status();
  ASSERT_GT(worker, 0);
  EXPECT_TRUE(WaitUntil([&] { return !ProcessRuns(worker); }, std::chrono::seconds(1)))
      << "worker " << worker << " still runs 1 s after the deadline";
  EXPECT_LT(Clock::now() - gave_up, std::chrono::seconds(1));
  // The launcher goes on with the next model.
  const absl::StatusOr<PartRecord> next = detector_->Detect(Path("next-ok"), Soon(), nullptr);
  EXPECT_TRUE(next.ok()) << next.status();
}

TEST_F(DetectorProcessTest, CancellationKillsTheWorkerAndDropsQueuedModels) {
  // One worker at once: "first" runs, "queued" waits behind it.
  std::atomic<bool> cancel_queued{false}, cancel_first{false};
  absl::StatusOr<PartRecord> first, queued;
  std::thread a([&] {
    first = detector_->Detect(Path("first"), Soon(), [&] { return cancel_first.load(); });
  });
  const pid_t worker = WorkerPid(Path("first"));
  ASSERT_GT(worker, 0);
  std::thread b([&] {
    queued = detector_->Detect(Path("queued"), Soon(), [&] { return cancel_queued.load(); });
  });
  ASSERT_TRUE(WaitUntil([&] { return detector_->pending() == 2; }, std::chrono::seconds(10)));
  cancel_queued = true;
  b.join();
  EXPECT_TRUE(absl::IsCancelled(queued.status())) << queued.status();
  const auto cancelled = Clock::now();
  cancel_first = true;
  a.join();
  EXPECT_TRUE(absl::IsCancelled(first.status())) << first.status();
  EXPECT_TRUE(WaitUntil([&] { return !ProcessRuns(worker); }, std::chrono::seconds(1)));
  EXPECT_LT(Clock::now() - cancelled, std::chrono::seconds(1));
  // The next model runs; the cancelled queued one never started.
  EXPECT_TRUE(detector_->Detect(Path("then-ok"), Soon(), nullptr).ok());
  EXPECT_FALSE(std::filesystem::exists(Path("queued") + ".pid"));
}

TEST_F(DetectorProcessTest, ALauncherThatDiesIsReported) {
  std::atomic<int> ends{0};
  detector_->SetEndHandler([&] { ++ends; });
  EXPECT_TRUE(detector_->alive());
  ASSERT_EQ(::kill(detector_->launcher_pid(), SIGKILL), 0);
  ASSERT_TRUE(WaitUntil([&] { return ends.load() == 1; }, std::chrono::seconds(10)));
  EXPECT_FALSE(detector_->alive());
  const absl::StatusOr<PartRecord> r = detector_->Detect(Path("late-ok"), Soon(), nullptr);
  EXPECT_TRUE(absl::IsUnavailable(r.status())) << r.status();
  detector_->SetEndHandler(nullptr);
}

TEST(DetectorProcessStartTest, RefusesAMultiThreadedProcess) {
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  std::thread other([&] {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return release; });
  });
  auto d = DetectorProcess::Start(PidThenHang, TestLimits(), 1);
  {
    std::lock_guard<std::mutex> lock(m);
    release = true;
  }
  cv.notify_all();
  other.join();
  ASSERT_FALSE(d.ok());
  EXPECT_TRUE(absl::IsFailedPrecondition(d.status())) << d.status();
  EXPECT_NE(d.status().message().find("2 threads"), std::string_view::npos) << d.status();
}

}  // namespace
}  // namespace isodex
