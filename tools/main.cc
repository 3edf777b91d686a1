// isodex: one command, subcommands. Each subcommand returns an absl::Status
// (tools/command_status.h); main prints a failure and maps it to the exit
// code.
#include <cstring>
#include <iostream>
#include <string>

#include "absl/status/status.h"
#include "eval/commands.h"
#include "tools/command_status.h"
#include "tools/commands.h"

namespace {

using isodex::cli::Command;

struct Subcommand {
  const char* name;
  const char* arguments;  // shown after the name in the help; may be empty
  const char* help;       // one line
  Command run;
};

// In the order of `isodex --help`.
constexpr Subcommand kSubcommands[] = {
    {"inspect", "MODEL", "read a model, build its sample net and signatures, summarise",
     isodex::cli::RunInspect},
    {"detect", "MODEL", "the symmetries of a model and the groups they form",
     isodex::cli::RunDetect},
    {"votes", "MODEL", "the isometry votes of a model, per class", isodex::cli::RunVotes},
    {"generate", "OUT_DIR", "write the project's own models with known geometry",
     isodex::cli::RunGenerate},
    {"evaluate", "DIR", "score detection against generated ground truth",
     isodex::cli::RunEvaluate},
    {"index", "PATH...", "detect and store every model under PATH (--db DB)",
     isodex::cli::RunIndex},
    {"parts", "", "list the parts of a database (--db DB)", isodex::cli::RunParts},
    {"show", "PART_ID", "the stored detection of a part (--db DB)", isodex::cli::RunShow},
    {"rm", "PART_ID...", "remove parts from a database (--db DB)", isodex::cli::RunRm},
    {"compact", "", "rewrite a database's parts in the compact form (--db DB)",
     isodex::cli::RunCompact},
    {"serve", "", "serve a database over gRPC (--db DB; docs/api.md)", isodex::cli::RunServe},
    {"query", "SUBCOMMAND", "call a running server: symmetries, similar, index, parts...",
     isodex::cli::RunQuery},
    {"loadtest", "", "load generator against a running server", isodex::cli::RunLoadTest},
    {"report", "MODEL", "a self-contained HTML 3-D report of the symmetries (-o FILE)",
     isodex::cli::RunReport},
    {"export", "MODEL", "binary glTF, faces coloured by patch, symmetries in extras",
     isodex::cli::RunExport},
    {"render", "MODEL", "a PNG snapshot of the report (headless Chromium)",
     isodex::cli::RunRender},
    {"similar", "PART_ID", "stored parts that share patches with a part (--db DB)",
     isodex::cli::RunSimilar},
    {"duplicates", "", "groups of near-identical parts of a database (--db DB)",
     isodex::cli::RunDuplicates},
    {"evaluate-similar", "DIR", "score similar on the generated family set (--db DB)",
     isodex::cli::RunEvaluateSimilar},
    {"evaluate-mechanical", "DIR", "score whole-part symmetry on generated mechanical parts",
     isodex::cli::RunEvaluateMechanical},
    {"evaluate-real", "PATH...", "score symmetry and similarity on real model files (--out DIR)",
     isodex::cli::RunEvaluateReal},
};

std::string Help() {
  std::string help =
      "isodex: symmetric and similar geometry in CAD models\n"
      "\n"
      "Usage: isodex COMMAND [ARGS...]\n"
      "\n"
      "Commands:\n";
  for (const Subcommand& c : kSubcommands) {
    std::string left = c.name;
    if (*c.arguments) left = left + " " + c.arguments;
    // The help column starts at 20, at least two spaces after the name.
    help += "  " + left + std::string(left.size() < 16 ? 18 - left.size() : 2, ' ') + c.help +
            "\n";
  }
  help += "\nRun 'isodex COMMAND --help' for the options of a command.\n";
  return help;
}

}  // namespace

int main(int argc, char** argv) {
  using isodex::cli::kExitOk;
  using isodex::cli::kExitUsage;
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    std::cout << Help();
    return argc < 2 ? kExitUsage : kExitOk;
  }
  const std::string command = argv[1];
  if (command == "--version") {
    std::cout << "isodex " << ISODEX_VERSION << " (" << ISODEX_DETECTOR_VERSION << ")\n";
    return kExitOk;
  }
  for (const Subcommand& c : kSubcommands) {
    if (command != c.name) continue;
    const absl::Status status = c.run(argc - 1, argv + 1);
    if (!status.ok() && !status.message().empty())
      std::cerr << "isodex " << isodex::cli::CommandName(status, c.name) << ": "
                << status.message() << "\n";
    return isodex::cli::ExitCode(status);
  }
  std::cerr << "isodex: unknown command '" << command << "' (see isodex --help)\n";
  return kExitUsage;
}
