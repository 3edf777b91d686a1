// model_mutants_tool OUT_DIR COUNT SEED FILE...: writes COUNT malformed
// copies of each FILE (drawn from SEED, as MalformedModelTest draws them)
// (tests/util/model_mutants.h) into OUT_DIR, named STEM.NNN.KIND.EXT, for running isodex commands
// on them by hand.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/util/model_mutants.h"

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: model_mutants_tool OUT_DIR COUNT SEED FILE...\n");
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path out_dir = argv[1];
  const int count = std::atoi(argv[2]);
  const uint64_t seed = std::strtoull(argv[3], nullptr, 10);
  fs::create_directories(out_dir);
  for (int a = 4; a < argc; ++a) {
    const fs::path in = argv[a];
    std::ifstream f(in, std::ios::binary);
    std::ostringstream text;
    text << f.rdbuf();
    const auto mutants = isodex::testing::MutantsOf(text.str(), count, seed);
    for (size_t i = 0; i < mutants.size(); ++i) {
      char number[24];
      std::snprintf(number, sizeof number, "%03zu", i);
      const fs::path out = out_dir / (in.stem().string() + "." + number + "." + mutants[i].kind +
                                      in.extension().string());
      std::ofstream(out, std::ios::binary) << mutants[i].bytes;
    }
  }
  return 0;
}
