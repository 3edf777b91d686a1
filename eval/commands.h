// The evaluation subcommands of isodex: model generation with ground truth
// and the scorers. Same contract as tools/commands.h.
#ifndef ISODEX_EVAL_COMMANDS_H_
#define ISODEX_EVAL_COMMANDS_H_

#include "absl/status/status.h"

namespace isodex::cli {

// argv[0] is the subcommand name.
absl::Status RunGenerate(int argc, char** argv);
absl::Status RunEvaluate(int argc, char** argv);
absl::Status RunEvaluateSimilar(int argc, char** argv);
absl::Status RunEvaluateMechanical(int argc, char** argv);
absl::Status RunEvaluateReal(int argc, char** argv);

}  // namespace isodex::cli

#endif  // ISODEX_EVAL_COMMANDS_H_
