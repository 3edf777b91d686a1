// The evaluation subcommands of isodex: model generation with ground truth
// and the scorers. Same contract as tools/commands.h.
#ifndef ISODEX_EVAL_COMMANDS_H_
#define ISODEX_EVAL_COMMANDS_H_

namespace isodex::cli {

// argv[0] is the subcommand name.
int RunGenerate(int argc, char** argv);
int RunEvaluate(int argc, char** argv);
int RunEvaluateSimilar(int argc, char** argv);
int RunEvaluateMechanical(int argc, char** argv);

}  // namespace isodex::cli

#endif  // ISODEX_EVAL_COMMANDS_H_
