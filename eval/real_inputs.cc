#include "eval/real_inputs.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <system_error>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "indexer/model_files.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

std::string NameOf(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.empty() ? "root" : name;
}

// The model files under the folder `root`, with ids and families.
std::vector<RealModel> ModelsUnder(const fs::path& root) {
  std::vector<RealModel> out;
  std::error_code ec;
  const std::string root_name = NameOf(root);
  for (auto it = fs::recursive_directory_iterator(root, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    if (!it->is_regular_file(ec) || !IsModelFileName(it->path().filename().string())) continue;
    const fs::path rel = it->path().lexically_relative(root);
    const auto first = rel.begin();
    const bool nested = std::next(first) != rel.end();
    out.push_back({it->path().string(), root_name + "/" + rel.generic_string(),
                   nested ? first->string() : root_name});
  }
  return out;
}

}  // namespace

absl::StatusOr<std::vector<RealModel>> FindRealModels(const std::vector<std::string>& inputs) {
  std::vector<RealModel> out;
  for (const std::string& input : inputs) {
    std::error_code ec;
    const fs::path p = fs::absolute(input, ec).lexically_normal();
    const fs::path root = p.has_filename() ? p : p.parent_path();
    if (!fs::exists(root, ec))
      return absl::NotFoundError(absl::StrCat(input, ": no such file or folder"));
    if (fs::is_directory(root, ec)) {
      std::vector<RealModel> found = ModelsUnder(root);
      out.insert(out.end(), found.begin(), found.end());
    } else if (IsModelFileName(root.filename().string())) {
      out.push_back({root.string(), NameOf(root), NameOf(root.parent_path())});
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat(input, ": not a model file (.step .stp .iges .igs .brep .brp) or a folder"));
    }
  }
  std::sort(out.begin(), out.end(),
            [](const RealModel& a, const RealModel& b) { return a.part_id < b.part_id; });
  for (size_t i = 1; i < out.size(); ++i)
    if (out[i].part_id == out[i - 1].part_id)
      return absl::InvalidArgumentError(absl::StrCat(
          "two inputs give the part id '", out[i].part_id, "': ", out[i - 1].path, " and ",
          out[i].path, " (give each folder once; folders need distinct names)"));
  return out;
}

std::vector<RealModel> SelectSubset(const std::vector<RealModel>& models, int32_t per_family,
                                    int32_t limit, int32_t skip, bool spread) {
  // Each family's positions in `models`, in order.
  std::map<std::string, std::vector<size_t>> by_family;
  for (size_t i = 0; i < models.size(); ++i) by_family[models[i].family].push_back(i);
  std::vector<bool> keep(models.size(), false);
  for (const auto& [family, at] : by_family) {
    const size_t first = std::min(at.size(), static_cast<size_t>(std::max(skip, 0)));
    const size_t rest = at.size() - first;
    const size_t n = per_family > 0 ? std::min(rest, static_cast<size_t>(per_family)) : rest;
    for (size_t k = 0; k < n; ++k)
      keep[at[first + (spread && n < rest ? k * rest / n : k)]] = true;
  }
  std::vector<RealModel> out;
  for (size_t i = 0; i < models.size(); ++i) {
    if (limit > 0 && static_cast<int32_t>(out.size()) >= limit) break;
    if (keep[i]) out.push_back(models[i]);
  }
  return out;
}

std::optional<SingleRowName> ParseSingleRowName(std::string_view file_name) {
  const size_t dot = file_name.rfind('.');
  const std::string_view stem = file_name.substr(0, dot);
  const size_t at = stem.find("_1x");
  if (at == std::string_view::npos) return std::nullopt;
  size_t end = at + 3;
  while (end < stem.size() && stem[end] >= '0' && stem[end] <= '9') ++end;
  SingleRowName out;
  if (end == at + 3 || (end < stem.size() && stem[end] != '_') ||
      !absl::SimpleAtoi(std::string(stem.substr(at + 3, end - at - 3)), &out.pins) || out.pins < 1)
    return std::nullopt;
  out.prefix = std::string(stem.substr(0, at + 1));
  out.variant = std::string(stem.substr(end));
  return out;
}

namespace {

// The models of one pin-header series and variant, by pin count.
using Series = std::map<int32_t, RealModel>;

// Every query of one family with its targets, sorted by variant and count.
std::vector<ContainsQuery> FamilyQueries(const std::map<std::string, Series>& series,
                                         int32_t span) {
  std::vector<ContainsQuery> out;
  for (const auto& [key, by_pins] : series)
    for (const auto& [pins, model] : by_pins) {
      ContainsQuery q{model, {}};
      for (int32_t k = 1; k <= span; ++k)
        if (auto it = by_pins.find(pins + k); it != by_pins.end()) q.targets.push_back(it->second);
      if (!q.targets.empty()) out.push_back(std::move(q));
    }
  return out;
}

}  // namespace

std::vector<ContainsQuery> PinHeaderQueries(const std::vector<RealModel>& models,
                                            int32_t per_family, int32_t span) {
  // family -> prefix + variant -> pins -> model
  std::map<std::string, std::map<std::string, Series>> families;
  for (const RealModel& m : models) {
    if (!absl::StartsWith(m.family, "Connector_PinHeader")) continue;
    const std::optional<SingleRowName> name =
        ParseSingleRowName(fs::path(m.path).filename().string());
    if (name) families[m.family][name->prefix + "|" + name->variant][name->pins] = m;
  }
  std::vector<ContainsQuery> out;
  if (per_family <= 0) return out;
  for (const auto& [family, series] : families) {
    const std::vector<ContainsQuery> all = FamilyQueries(series, span);
    const size_t n = std::min(all.size(), static_cast<size_t>(per_family));
    // Evenly spaced: query i of n is all[floor(i * size / n)].
    for (size_t i = 0; i < n; ++i) out.push_back(all[i * all.size() / n]);
  }
  return out;
}

}  // namespace isodex
