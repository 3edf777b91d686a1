#include "tools/args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "tools/command_status.h"

namespace isodex::cli {

Args::Args(std::string command, std::string usage, std::string description)
    : command_(std::move(command)),
      usage_(std::move(usage)),
      description_(std::move(description)) {}

void Args::Option(const std::string& name, const std::string& value_name,
                  const std::string& help, const std::string& default_text) {
  specs_.push_back({name, value_name, help, default_text, true});
}

void Args::Flag(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, "", false});
}

void Args::Positional(const std::string& name, const std::string& help) {
  positional_help_.push_back({name, help});
}

absl::Status Args::Parse(int argc, char** argv, int first) {
  bool only_positional = false;
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (only_positional || arg.size() < 2 || arg[0] != '-' || arg == "-") {
      positional_.push_back(arg);
      continue;
    }
    if (arg == "--") {
      only_positional = true;
      continue;
    }
    if (arg == "-h" || arg == "--help") {
      help_ = true;
      continue;
    }
    std::string name = arg.substr(arg.rfind('-', 1) == 1 ? 2 : 1);
    std::optional<std::string> inline_value;
    if (size_t eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const Spec* spec = nullptr;
    for (const Spec& s : specs_)
      if (s.name == name) spec = &s;
    if (!spec)
      return absl::InvalidArgumentError(
          absl::StrCat("unknown option '", arg, "' (see ", command_, " --help)"));
    if (!spec->takes_value) {
      if (inline_value)
        return absl::InvalidArgumentError(
            absl::StrCat("option --", name, " takes no value"));
      values_[name] = "1";
      continue;
    }
    if (inline_value) {
      values_[name] = *inline_value;
    } else if (i + 1 < argc) {
      values_[name] = argv[++i];
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("option --", name, " needs a value (", spec->value_name, ")"));
    }
  }
  return absl::OkStatus();
}

std::string Args::Help() const {
  std::ostringstream out;
  out << "Usage: " << usage_ << "\n\n" << description_ << "\n";
  if (!positional_help_.empty()) {
    out << "\nArguments:\n";
    for (const auto& [name, help] : positional_help_) {
      out << "  " << name;
      out << std::string(name.size() < 24 ? 24 - name.size() : 1, ' ') << help << "\n";
    }
  }
  out << "\nOptions:\n";
  for (const Spec& s : specs_) {
    std::string left = (s.name.size() == 1 ? "-" : "--") + s.name +
                       (s.takes_value ? " " + s.value_name : "");
    out << "  " << left << std::string(left.size() < 24 ? 24 - left.size() : 1, ' ') << s.help;
    if (!s.default_text.empty()) out << " (default: " << s.default_text << ")";
    out << "\n";
  }
  out << "  -h, --help" << std::string(14, ' ') << "show this help and exit\n";
  return out.str();
}

bool Args::Has(const std::string& name) const { return values_.count(name) > 0; }

std::optional<std::string> Args::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Args::GetOr(const std::string& name, const std::string& fallback) const {
  return Get(name).value_or(fallback);
}

absl::StatusOr<double> Args::GetDouble(const std::string& name, double fallback,
                                       double min, double max) const {
  auto v = Get(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v->c_str(), &end);
  if (v->empty() || *end != '\0' || errno != 0 || !std::isfinite(d))
    return absl::InvalidArgumentError(
        absl::StrCat("--", name, " expects a number, got '", *v, "'"));
  if (d < min || d > max)
    return absl::InvalidArgumentError(absl::StrCat("--", name, " must be in [",
                                                   min, ", ", max, "], got ", *v));
  return d;
}

absl::StatusOr<int64_t> Args::GetInt(const std::string& name, int64_t fallback, int64_t min,
                                     int64_t max) const {
  auto v = Get(name);
  if (!v) return fallback;
  char* end = nullptr;
  errno = 0;
  const long long n = std::strtoll(v->c_str(), &end, 10);
  if (v->empty() || *end != '\0' || errno != 0)
    return absl::InvalidArgumentError(
        absl::StrCat("--", name, " expects an integer, got '", *v, "'"));
  if (n < min || n > max)
    return absl::InvalidArgumentError(absl::StrCat("--", name, " must be in [",
                                                   min, ", ", max, "], got ", *v));
  return static_cast<int64_t>(n);
}

std::optional<absl::Status> ParseOrHelp(Args& args, int argc, char** argv, int first) {
  if (absl::Status s = args.Parse(argc, argv, first); !s.ok()) return AsUsageError(s);
  if (!args.help_requested()) return std::nullopt;
  std::cout << args.Help();
  return absl::OkStatus();
}

}  // namespace isodex::cli
