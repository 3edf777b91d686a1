#include "tests/util/model_mutants.h"

#include <algorithm>
#include <cctype>
#include <random>
#include <utility>

namespace isodex::testing {
namespace {

using Rng = std::mt19937_64;

size_t Uniform(Rng& rng, size_t n) {  // in [0, n), n > 0
  return std::uniform_int_distribution<size_t>(0, n - 1)(rng);
}

// [begin, end) of each number in the text: digits with an optional sign,
// point and exponent, not part of a word or of an entity name (#12).
std::vector<std::pair<size_t, size_t>> Numbers(const std::string& s, bool integers_only) {
  std::vector<std::pair<size_t, size_t>> out;
  size_t i = 0;
  while (i < s.size()) {
    const bool starts = std::isdigit(static_cast<unsigned char>(s[i])) &&
                        (i == 0 || !(std::isalnum(static_cast<unsigned char>(s[i - 1])) ||
                                     s[i - 1] == '#' || s[i - 1] == '_' || s[i - 1] == '.'));
    if (!starts) {
      ++i;
      continue;
    }
    size_t b = i > 0 && s[i - 1] == '-' ? i - 1 : i;
    size_t e = i;
    bool integer = true;
    while (e < s.size() &&
           (std::isdigit(static_cast<unsigned char>(s[e])) || s[e] == '.' || s[e] == 'e' ||
            s[e] == 'E' ||
            ((s[e] == '-' || s[e] == '+') && (s[e - 1] == 'e' || s[e - 1] == 'E')))) {
      if (!std::isdigit(static_cast<unsigned char>(s[e]))) integer = false;
      ++e;
    }
    if (!integers_only || integer) out.push_back({b, e});
    i = e;
  }
  return out;
}

// Line starts (offsets) of the text.
std::vector<size_t> LineStarts(const std::string& s) {
  std::vector<size_t> out = {0};
  for (size_t i = 0; i + 1 < s.size(); ++i)
    if (s[i] == '\n') out.push_back(i + 1);
  return out;
}

std::string Truncate(const std::string& s, Rng& rng) {
  return s.substr(0, s.size() / 20 + Uniform(rng, s.size() * 9 / 10 + 1));
}

std::string Flip(std::string s, Rng& rng) {
  const size_t flips = 1 + Uniform(rng, 8);
  for (size_t k = 0; k < flips && !s.empty(); ++k)
    s[Uniform(rng, s.size())] ^= static_cast<char>(1 + Uniform(rng, 255));
  return s;
}

std::string Replace(std::string s, const std::vector<std::pair<size_t, size_t>>& spots,
                    const std::vector<std::string>& values, size_t how_many, Rng& rng) {
  if (spots.empty()) return s;
  std::vector<std::pair<size_t, size_t>> chosen;
  for (size_t k = 0; k < how_many; ++k) chosen.push_back(spots[Uniform(rng, spots.size())]);
  std::sort(chosen.rbegin(), chosen.rend());  // from the end: offsets stay valid
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  for (const auto& [b, e] : chosen) s.replace(b, e - b, values[Uniform(rng, values.size())]);
  return s;
}

std::string Extreme(const std::string& s, Rng& rng) {
  static const std::vector<std::string> kValues = {
      "1e308", "-1e308", "1e-320", "1e999", "nan", "-inf", "0", "-0.0", "4.9e-324", "1.7e308"};
  return Replace(s, Numbers(s, false), kValues, 1 + Uniform(rng, 4), rng);
}

std::string Count(const std::string& s, Rng& rng) {
  static const std::vector<std::string> kValues = {"2147483647", "1000000000", "99999999",
                                                   "-1",         "4294967296", "65536"};
  return Replace(s, Numbers(s, true), kValues, 1 + Uniform(rng, 2), rng);
}

std::string Drop(const std::string& s, Rng& rng) {
  const std::vector<size_t> lines = LineStarts(s);
  const size_t first = Uniform(rng, lines.size());
  const size_t last = std::min(lines.size(), first + 1 + Uniform(rng, 10));
  const size_t b = lines[first], e = last < lines.size() ? lines[last] : s.size();
  return s.substr(0, b) + s.substr(e);
}

std::string Repeat(const std::string& s, Rng& rng) {
  const std::vector<size_t> lines = LineStarts(s);
  const size_t first = Uniform(rng, lines.size());
  const size_t last = std::min(lines.size(), first + 1 + Uniform(rng, 20));
  const size_t b = lines[first], e = last < lines.size() ? lines[last] : s.size();
  const std::string block = s.substr(b, e - b);
  const size_t copies = 1 + Uniform(rng, 3);
  std::string out = s.substr(0, e);
  for (size_t k = 0; k < copies; ++k) out += block;
  return out + s.substr(e);
}

}  // namespace

std::vector<Mutant> MutantsOf(const std::string& bytes, int count, uint64_t seed) {
  static const char* const kKinds[] = {"truncate", "flip", "extreme", "drop", "repeat", "count"};
  std::vector<Mutant> out;
  if (bytes.empty()) return out;
  for (int i = 0; i < count; ++i) {
    Rng rng(seed * 1000003 + static_cast<uint64_t>(i));
    const std::string kind = kKinds[i % 6];
    std::string m;
    if (kind == "truncate") m = Truncate(bytes, rng);
    if (kind == "flip") m = Flip(bytes, rng);
    if (kind == "extreme") m = Extreme(bytes, rng);
    if (kind == "drop") m = Drop(bytes, rng);
    if (kind == "repeat") m = Repeat(bytes, rng);
    if (kind == "count") m = Count(bytes, rng);
    out.push_back({kind, std::move(m)});
  }
  return out;
}

}  // namespace isodex::testing
