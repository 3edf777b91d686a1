// The answers of an evaluation's queries, kept across runs: `isodex
// evaluate-real`'s similar stage takes hours on the whole development
// corpus (2,329 queries of 20 verified candidates each), longer than one
// sitting. One append-only text file; each line is the answer to one query
// under a key that names everything the answer depends on (the store's
// searchable content, the binary that answered, the query's options). A
// line of another key, or one that does not parse (a run killed while
// writing it), is ignored: that query runs again. Nothing read back is
// trusted beyond its parse.
#ifndef ISODEX_EVAL_ANSWER_CACHE_H_
#define ISODEX_EVAL_ANSWER_CACHE_H_

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "eval/real_scores.h"

namespace isodex {

struct CachedAnswer {
  double ms = 0.0;  // what the query took when it ran
  std::vector<RankedPart> parts;
};

// One line: key, query, ms, the part count, then per part its id, mirrored
// (0 or 1) and coverage (17 significant digits, so that it reads back
// exactly), then "end" (a line cut short anywhere does not parse),
// tab-separated, ending in a newline. Nullopt when a field holds
// a tab or a newline (such an answer is not kept).
std::optional<std::string> AnswerLine(std::string_view key, std::string_view query,
                                      const CachedAnswer& answer);

// The query and answer of a line (without its newline) of key `key`;
// nullopt for another key or anything that is not a whole line of the
// format above (non-finite or negative numbers, a count that does not
// match the fields, a coverage outside [0, 1]).
std::optional<std::pair<std::string, CachedAnswer>> ParseAnswerLine(std::string_view line,
                                                                     std::string_view key);

class AnswerCache {
 public:
  // Reads the lines of `key` from `path` (none when it does not exist; the
  // last answer of a query wins) and opens it for appending. Errors name
  // the file.
  static absl::StatusOr<std::unique_ptr<AnswerCache>> Open(const std::string& path,
                                                           std::string key);
  ~AnswerCache();
  AnswerCache(const AnswerCache&) = delete;
  AnswerCache& operator=(const AnswerCache&) = delete;

  // The kept answer to `query`, if any (a copy: Add may run meanwhile).
  std::optional<CachedAnswer> Find(const std::string& query) const;
  // Keeps an answer: appended to the file and flushed. An answer that
  // cannot be written as a line is kept in memory only. Thread-safe.
  absl::Status Add(const std::string& query, const CachedAnswer& answer);
  // Answers of the key read from the file when it was opened.
  int64_t loaded() const { return loaded_; }

 private:
  AnswerCache(std::string path, std::string key) : path_(std::move(path)), key_(std::move(key)) {}

  std::string path_;
  std::string key_;
  std::FILE* file_ = nullptr;
  int64_t loaded_ = 0;
  mutable std::mutex mu_;
  std::map<std::string, CachedAnswer> answers_;
};

}  // namespace isodex

#endif  // ISODEX_EVAL_ANSWER_CACHE_H_
