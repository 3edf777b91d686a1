// The isodex subcommands. Each returns the process exit code:
// 0 success, 1 the input could not be processed, 2 bad usage.
#ifndef ISODEX_TOOLS_COMMANDS_H_
#define ISODEX_TOOLS_COMMANDS_H_

#include <string>

#include "core/detection.h"

namespace isodex::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

// argv[0] is the subcommand name.
int RunInspect(int argc, char** argv);
int RunVotes(int argc, char** argv);
int RunDetect(int argc, char** argv);
int RunIndex(int argc, char** argv);
int RunParts(int argc, char** argv);
int RunShow(int argc, char** argv);
int RunRm(int argc, char** argv);
int RunServe(int argc, char** argv);
int RunQuery(int argc, char** argv);
int RunLoadTest(int argc, char** argv);
int RunReport(int argc, char** argv);
int RunExport(int argc, char** argv);
int RunRender(int argc, char** argv);
int RunSimilar(int argc, char** argv);
int RunDuplicates(int argc, char** argv);

// One symmetry in two lines (detect and show print it).
std::string DescribeSymmetry(const Symmetry& s);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_COMMANDS_H_
