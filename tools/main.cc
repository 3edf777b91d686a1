// isodex: one command, subcommands.
#include <cstring>
#include <iostream>
#include <string>

#include "eval/commands.h"
#include "tools/commands.h"

namespace {

constexpr char kHelp[] =
    "isodex: symmetric and similar geometry in CAD models\n"
    "\n"
    "Usage: isodex COMMAND [ARGS...]\n"
    "\n"
    "Commands:\n"
    "  inspect MODEL     read a model, build its sample net and signatures, summarise\n"
    "  detect MODEL      the symmetries of a model and the groups they form\n"
    "  votes MODEL       the isometry votes of a model, per class\n"
    "  generate OUT_DIR  write the project's own models with known geometry\n"
    "  evaluate DIR      score detection against generated ground truth\n"
    "  index PATH...     detect and store every model under PATH (--db FILE)\n"
    "  parts             list the parts of a database (--db FILE)\n"
    "  show PART_ID      the stored detection of a part (--db FILE)\n"
    "  rm PART_ID...     remove parts from a database (--db FILE)\n"
    "  serve             serve a database over gRPC (--db FILE; docs/api.md)\n"
    "  query SUBCOMMAND  call a running server: symmetries, similar, index, parts...\n"
    "  loadtest          load generator against a running server\n"
    "  report MODEL      a self-contained HTML 3-D report of the symmetries (-o FILE)\n"
    "  export MODEL      binary glTF, faces coloured by patch, symmetries in extras\n"
    "  render MODEL      a PNG snapshot of the report (headless Chromium)\n"
    "  similar PART_ID   stored parts that share patches with a part (--db FILE)\n"
    "  duplicates        groups of near-identical parts of a database (--db FILE)\n"
    "  evaluate-similar DIR  score similar on the generated family set (--db FILE)\n"
    "  evaluate-mechanical DIR  score whole-part symmetry on generated mechanical parts\n"
    "\n"
    "Run 'isodex COMMAND --help' for the options of a command.\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace isodex::cli;
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    std::cout << kHelp;
    return argc < 2 ? kExitUsage : kExitOk;
  }
  const std::string command = argv[1];
  if (command == "--version") {
    std::cout << "isodex " << ISODEX_VERSION << " (" << ISODEX_DETECTOR_VERSION << ")\n";
    return kExitOk;
  }
  if (command == "inspect") return RunInspect(argc - 1, argv + 1);
  if (command == "generate") return RunGenerate(argc - 1, argv + 1);
  if (command == "votes") return RunVotes(argc - 1, argv + 1);
  if (command == "detect") return RunDetect(argc - 1, argv + 1);
  if (command == "evaluate") return RunEvaluate(argc - 1, argv + 1);
  if (command == "index") return RunIndex(argc - 1, argv + 1);
  if (command == "parts") return RunParts(argc - 1, argv + 1);
  if (command == "show") return RunShow(argc - 1, argv + 1);
  if (command == "rm") return RunRm(argc - 1, argv + 1);
  if (command == "serve") return RunServe(argc - 1, argv + 1);
  if (command == "query") return RunQuery(argc - 1, argv + 1);
  if (command == "loadtest") return RunLoadTest(argc - 1, argv + 1);
  if (command == "report") return RunReport(argc - 1, argv + 1);
  if (command == "export") return RunExport(argc - 1, argv + 1);
  if (command == "render") return RunRender(argc - 1, argv + 1);
  if (command == "similar") return RunSimilar(argc - 1, argv + 1);
  if (command == "duplicates") return RunDuplicates(argc - 1, argv + 1);
  if (command == "evaluate-similar") return RunEvaluateSimilar(argc - 1, argv + 1);
  if (command == "evaluate-mechanical") return RunEvaluateMechanical(argc - 1, argv + 1);
  std::cerr << "isodex: unknown command '" << command << "' (see isodex --help)\n";
  return kExitUsage;
}
