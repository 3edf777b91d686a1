// The real models an evaluation runs on (isodex evaluate-real, issue 14):
// model files found under the given files and folders, their part ids and
// families, a deterministic subset, and the single-row pin headers whose
// `contains` queries are scored. File names and directory listings only:
// no file content is read here.
#ifndef ISODEX_EVAL_REAL_INPUTS_H_
#define ISODEX_EVAL_REAL_INPUTS_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace isodex {

struct RealModel {
  std::string path;  // absolute, lexically normal
  // The store key: the name of the folder given, '/', the path under it
  // with its extension ("kicad/Package_SO/SOIC-8.step"); a file given
  // directly: its file name. The extension keeps a.stp and a.igs apart.
  std::string part_id;
  // The immediate subfolder of the given folder the file lies in
  // ("Package_SO"); for a file directly in the folder, the folder's name;
  // for a file given directly, its parent folder's name.
  std::string family;
};

// The model files (IsModelFileName) under each input: a folder, walked
// recursively (symbolic links to folders not followed), or a model file.
// Sorted by part id. Errors, naming the input: NotFound when it does not
// exist; InvalidArgument for a file without a model extension, or for two
// inputs that give the same part id (the same folder twice, two folders
// of one name).
absl::StatusOr<std::vector<RealModel>> FindRealModels(const std::vector<std::string>& inputs);

// A deterministic subset of `models` (sorted by part id): of each family,
// skip its first `skip` models, then take `per_family` (0: all) of the
// rest, the first ones or, with `spread`, evenly spread over the rest
// (the i-th of n at position floor(i * rest / n)); then the first `limit`
// of those (0: all), in part id order. Skipping the models a table was
// tuned on and spreading over the others gives a held-out sample.
std::vector<RealModel> SelectSubset(const std::vector<RealModel>& models, int32_t per_family,
                                    int32_t limit, int32_t skip = 0, bool spread = false);

// A single-row pin header's file name, "PinHeader_1x05_P2.54mm_Vertical.step":
// prefix "PinHeader_", pins 5, variant "_P2.54mm_Vertical" (what follows
// the count, extension removed: vertical, horizontal, SMD...). nullopt for
// any other name (2x05, no count).
struct SingleRowName {
  std::string prefix;
  int32_t pins = 0;
  std::string variant;
};
std::optional<SingleRowName> ParseSingleRowName(std::string_view file_name);

// A `contains` query (issue 14, 2c): the whole 1xN part as a face query
// must find the same variant's 1x(N+1) ... 1x(N+span) of its family.
struct ContainsQuery {
  RealModel query;
  std::vector<RealModel> targets;  // those that exist, by pin count
};

// The queries of the pin-header families among `models` (families whose
// name starts with "Connector_PinHeader"): every 1xN model with at least
// one target, then per family at most `per_family` of them (0: none),
// evenly spaced over the family's queries sorted by variant and pin count.
std::vector<ContainsQuery> PinHeaderQueries(const std::vector<RealModel>& models,
                                            int32_t per_family, int32_t span = 5);

}  // namespace isodex

#endif  // ISODEX_EVAL_REAL_INPUTS_H_
