// Malformed copies of real model files (STEP, IGES, BREP text) for the
// reader-isolation tests and model_mutants_tool: truncations, byte flips,
// extreme numbers, dropped and repeated lines, absurd counts. Generated at
// run time from a seed, never committed.
#ifndef ISODEX_TESTS_UTIL_MODEL_MUTANTS_H_
#define ISODEX_TESTS_UTIL_MODEL_MUTANTS_H_

#include <cstdint>
#include <string>
#include <vector>

namespace isodex::testing {

struct Mutant {
  std::string kind;   // "truncate", "flip", "extreme", "drop", "repeat", "count"
  std::string bytes;  // the damaged file
};

// `count` mutants of `bytes`, the kinds in turn (count / 6 of each, the
// first kinds one more), each drawn from `seed` and its position: the same
// arguments give the same mutants.
std::vector<Mutant> MutantsOf(const std::string& bytes, int count, uint64_t seed);

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_MODEL_MUTANTS_H_
