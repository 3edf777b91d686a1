#include "tests/util/processes.h"

#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace isodex::testing {
namespace {

// State and parent of /proc/PID/stat (fields 3 and 4); false if gone.
bool ReadStat(pid_t pid, char* state, pid_t* parent) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!std::getline(in, text)) return false;
  const size_t close = text.rfind(')');  // the command may hold spaces
  if (close == std::string::npos) return false;
  std::istringstream rest(text.substr(close + 1));
  long ppid = 0;
  rest >> *state >> ppid;
  *parent = static_cast<pid_t>(ppid);
  return static_cast<bool>(rest);
}

}  // namespace

bool ProcessRuns(pid_t pid) {
  char state = 0;
  pid_t parent = 0;
  return ReadStat(pid, &state, &parent) && state != 'Z' && state != 'X';
}

std::vector<pid_t> ChildrenOf(pid_t pid) {
  std::vector<pid_t> out;
  DIR* dir = ::opendir("/proc");
  if (dir == nullptr) return out;
  while (const dirent* e = ::readdir(dir)) {
    char* end = nullptr;
    const long p = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0') continue;
    char state = 0;
    pid_t parent = 0;
    if (ReadStat(static_cast<pid_t>(p), &state, &parent) && parent == pid && state != 'Z')
      out.push_back(static_cast<pid_t>(p));
  }
  ::closedir(dir);
  std::sort(out.begin(), out.end());
  return out;
}

bool MemoryContains(pid_t pid, const std::string& needle) {
  const std::string base = "/proc/" + std::to_string(pid);
  std::ifstream maps(base + "/maps");
  const int mem = ::open((base + "/mem").c_str(), O_RDONLY);
  if (!maps || mem < 0) {
    if (mem >= 0) ::close(mem);
    return false;
  }
  bool found = false;
  std::string line;
  while (!found && std::getline(maps, line)) {
    std::istringstream f(line);
    std::string range, perms, offset, device, inode, path;
    f >> range >> perms >> offset >> device >> inode >> path;
    // Private writable memory: heap, stacks, anonymous maps, .data/.bss.
    if (perms.size() < 4 || perms[1] != 'w' || perms[3] != 'p') continue;
    const size_t dash = range.find('-');
    uint64_t at = std::stoull(range.substr(0, dash), nullptr, 16);
    const uint64_t end = std::stoull(range.substr(dash + 1), nullptr, 16);
    std::string block(1 << 20, '\0'), carry;
    for (; at < end && !found; at += block.size()) {
      const size_t n = static_cast<size_t>(std::min<uint64_t>(block.size(), end - at));
      const ssize_t got = ::pread(mem, block.data(), n, static_cast<off_t>(at));
      if (got <= 0) break;
      const std::string window = carry + block.substr(0, static_cast<size_t>(got));
      found = window.find(needle) != std::string::npos;
      carry = window.substr(window.size() - std::min(window.size(), needle.size()));
    }
  }
  ::close(mem);
  return found;
}

long StatusKb(pid_t pid, const std::string& name) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  const std::string key = name + ":";
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) return std::stol(line.substr(key.size()));
  return 0;
}

}  // namespace isodex::testing
