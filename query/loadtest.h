// A load generator for the isodex gRPC service (`isodex loadtest`): N
// client threads, each with its own channel, call a weighted mix of RPCs
// for a while and record every call's latency and status.
#ifndef ISODEX_QUERY_LOADTEST_H_
#define ISODEX_QUERY_LOADTEST_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "query/client.h"

namespace isodex {

struct LoadOptions {
  ClientOptions client;
  int32_t clients = 8;       // threads, each with its own channel
  double duration_s = 10.0;  // how long they call
  // Weights of the calls in the mix (>= 0, not all 0). "unknown" is a
  // GetSymmetries of a part that does not exist: it must get NOT_FOUND.
  double w_symmetries = 1.0, w_get_part = 0.0, w_list = 0.0, w_similar = 0.0, w_index = 0.0,
         w_unknown = 0.0;
  // Parts to query; empty: every indexed part the server lists.
  std::vector<std::string> part_ids;
  // When > 0 and there are more parts: that many of them, drawn at random
  // (seeded by `seed`), so that a large store is queried on a fixed sample.
  int32_t sample_parts = 0;
  // Model files uploaded by IndexPart calls (required when w_index > 0),
  // under part ids "loadtest/<client>/<file stem>", detected again each time.
  std::vector<std::string> upload_files;
  int32_t similar_top_k = 5;
  // Pause of each client between its calls, ms (0: back to back).
  double pause_ms = 0.0;
  uint64_t seed = 1;
};

struct MethodStats {
  std::string method;
  int64_t calls = 0, ok = 0;
  std::map<std::string, int64_t> errors;  // status code name -> count
  std::string first_error;                // the message of the first failure
  double qps = 0.0;
  double mean_ms = 0, p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
};

struct LoadReport {
  int32_t clients = 0;
  double wall_s = 0.0;
  int64_t parts = 0;  // parts queried from
  std::vector<MethodStats> methods;  // those called, by name
  int64_t calls = 0, failed = 0;     // failed: a status other than the expected one
};

// Runs the load. InvalidArgument for bad options; the server's error when
// the part list cannot be read or holds no indexed part.
absl::StatusOr<LoadReport> RunLoad(const LoadOptions& options);

// A readable table of the report.
std::string FormatLoadReport(const LoadReport& report);

}  // namespace isodex

#endif  // ISODEX_QUERY_LOADTEST_H_
