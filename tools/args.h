// A small command-line parser for isodex subcommands: declared options with
// help text, --help, and errors that name the offending argument.
#ifndef ISODEX_TOOLS_ARGS_H_
#define ISODEX_TOOLS_ARGS_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace isodex::cli {

class Args {
 public:
  // `usage` is the synopsis line, `description` a paragraph under it.
  Args(std::string command, std::string usage, std::string description);

  // Declares an option taking a value (--name VALUE or --name=VALUE).
  // `value_name` shows in help; `default_text` documents the default.
  void Option(const std::string& name, const std::string& value_name,
              const std::string& help, const std::string& default_text = "");
  // Declares a flag without value.
  void Flag(const std::string& name, const std::string& help);
  // Declares positional arguments (documentation only; counts are checked
  // with Positional()).
  void Positional(const std::string& name, const std::string& help);

  // Parses argv[first..argc). Returns InvalidArgument naming the argument on
  // an unknown option, a missing value. help_requested() is set by -h/--help.
  absl::Status Parse(int argc, char** argv, int first);

  bool help_requested() const { return help_; }
  std::string Help() const;

  bool Has(const std::string& name) const;
  std::optional<std::string> Get(const std::string& name) const;
  std::string GetOr(const std::string& name, const std::string& fallback) const;
  // Typed getters: InvalidArgument naming the option when the value does not
  // parse or is out of [min, max].
  absl::StatusOr<double> GetDouble(const std::string& name, double fallback,
                                   double min, double max) const;
  absl::StatusOr<int64_t> GetInt(const std::string& name, int64_t fallback,
                                 int64_t min, int64_t max) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  struct Spec {
    std::string name, value_name, help, default_text;
    bool takes_value;
  };
  std::string command_, usage_, description_;
  std::vector<Spec> specs_;
  std::vector<std::pair<std::string, std::string>> positional_help_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
  bool help_ = false;
};

// For a command: parses argv[first..) into `args`. Returns the status the
// command ends with: a usage error naming a bad argument, or OK after
// printing the help on stdout (-h/--help); nullopt when the command goes on.
std::optional<absl::Status> ParseOrHelp(Args& args, int argc, char** argv, int first = 1);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_ARGS_H_
