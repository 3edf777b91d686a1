#include "eval/answer_cache.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"

namespace isodex {
namespace {

bool Plain(std::string_view s) { return s.find_first_of("\t\n\r") == std::string_view::npos; }

}  // namespace

std::optional<std::string> AnswerLine(std::string_view key, std::string_view query,
                                      const CachedAnswer& answer) {
  if (key.empty() || !Plain(key) || query.empty() || !Plain(query)) return std::nullopt;
  std::string line = absl::StrFormat("%s\t%s\t%.17g\t%d", key, query, answer.ms,
                                     answer.parts.size());
  for (const RankedPart& p : answer.parts) {
    if (p.part_id.empty() || !Plain(p.part_id)) return std::nullopt;
    absl::StrAppendFormat(&line, "\t%s\t%d\t%.17g", p.part_id, p.mirrored ? 1 : 0, p.coverage);
  }
  line += "\tend\n";
  return line;
}

std::optional<std::pair<std::string, CachedAnswer>> ParseAnswerLine(std::string_view line,
                                                                     std::string_view key) {
  const std::vector<absl::string_view> f =
      absl::StrSplit(absl::string_view(line.data(), line.size()), '\t');
  if (f.size() < 4 || f[0] != absl::string_view(key.data(), key.size()) || f[1].empty())
    return std::nullopt;
  CachedAnswer a;
  int64_t n = 0;
  if (!absl::SimpleAtod(f[2], &a.ms) || !std::isfinite(a.ms) || a.ms < 0) return std::nullopt;
  if (!absl::SimpleAtoi(f[3], &n) || n < 0 || f.size() != 5 + 3 * static_cast<size_t>(n) ||
      f.back() != "end")
    return std::nullopt;
  for (int64_t i = 0; i < n; ++i) {
    RankedPart p;
    p.part_id = std::string(f[4 + 3 * i]);
    const absl::string_view mirrored = f[5 + 3 * i];
    if (p.part_id.empty() || (mirrored != "0" && mirrored != "1")) return std::nullopt;
    p.mirrored = mirrored == "1";
    if (!absl::SimpleAtod(f[6 + 3 * i], &p.coverage) || !(p.coverage >= 0 && p.coverage <= 1))
      return std::nullopt;
    a.parts.push_back(std::move(p));
  }
  return std::make_pair(std::string(f[1]), std::move(a));
}

absl::StatusOr<std::unique_ptr<AnswerCache>> AnswerCache::Open(const std::string& path,
                                                               std::string key) {
  std::unique_ptr<AnswerCache> cache(new AnswerCache(path, std::move(key)));
  bool cut = false;  // the file ends in a line without its newline
  {
    std::ifstream in(path);
    std::string line;
    // A line is whole only when its newline was written: getline at the end
    // of a file without one sets eof, and that line is dropped.
    while (std::getline(in, line)) {
      if (in.eof()) {
        cut = !line.empty();
        break;
      }
      if (auto parsed = ParseAnswerLine(line, cache->key_))
        cache->answers_[parsed->first] = std::move(parsed->second);
    }
    if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read error"));
  }
  cache->loaded_ = static_cast<int64_t>(cache->answers_.size());
  cache->file_ = std::fopen(path.c_str(), "a");
  if (cache->file_ == nullptr)
    return absl::UnavailableError(absl::StrCat(path, ": ", std::strerror(errno)));
  // The cut line is ended, so the next answer starts a line of its own.
  if (cut && (std::fputs("\n", cache->file_) < 0 || std::fflush(cache->file_) != 0))
    return absl::UnavailableError(absl::StrCat(path, ": ", std::strerror(errno)));
  return cache;
}

AnswerCache::~AnswerCache() {
  if (file_ != nullptr) std::fclose(file_);
}

std::optional<CachedAnswer> AnswerCache::Find(const std::string& query) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = answers_.find(query);
  if (it == answers_.end()) return std::nullopt;
  return it->second;
}

absl::Status AnswerCache::Add(const std::string& query, const CachedAnswer& answer) {
  const std::optional<std::string> line = AnswerLine(key_, query, answer);
  std::lock_guard<std::mutex> lock(mu_);
  answers_[query] = answer;
  if (!line) return absl::OkStatus();
  if (std::fputs(line->c_str(), file_) < 0 || std::fflush(file_) != 0)
    return absl::UnavailableError(absl::StrCat(path_, ": ", std::strerror(errno)));
  return absl::OkStatus();
}

}  // namespace isodex
