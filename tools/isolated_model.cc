#include "tools/isolated_model.h"

#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "indexer/detect_file.h"
#include "indexer/record_wire.h"
#include "tools/command_status.h"

namespace isodex::cli {

void AddWorkerOptions(Args& args, const std::string& timeout_help) {
  const WorkerLimits defaults;
  args.Option("timeout", "S",
              timeout_help.empty()
                  ? "give up on reading the model after S seconds (it is read in a worker process)"
                  : timeout_help,
              absl::StrCat(kDefaultModelTimeoutS));
  args.Option("max-memory-mb", "M",
              "address space limit of the worker reading the model, MiB (0: none)",
              absl::StrCat(defaults.max_memory_mb));
}

absl::StatusOr<WorkerLimits> GetWorkerLimits(const Args& args) {
  const WorkerLimits defaults;
  absl::StatusOr<double> timeout = args.GetDouble("timeout", kDefaultModelTimeoutS, 0.001, 86400);
  absl::StatusOr<int64_t> memory =
      args.GetInt("max-memory-mb", defaults.max_memory_mb, 0, int64_t{1} << 30);
  ISODEX_RETURN_IF_ERROR(AsUsageError(FirstError({timeout.status(), memory.status()})));
  WorkerLimits limits;
  limits.timeout_s = *timeout;
  limits.max_memory_mb = *memory;
  return limits;
}

absl::StatusOr<std::string> RunInWorker(const std::string& path, ModelBytesWork work,
                                        const WorkerLimits& limits) {
  absl::StatusOr<std::string> bytes = RunModelWorker(path, std::move(work), limits);
  if (bytes.ok() || absl::StartsWith(bytes.status().message(), path)) return bytes;
  return absl::Status(bytes.status().code(), absl::StrCat(path, ": ", bytes.status().message()));
}

absl::StatusOr<nlohmann::json> RunJsonInWorker(const std::string& path, JsonWork work,
                                               const WorkerLimits& limits) {
  ISODEX_ASSIGN_OR_RETURN(
      const std::string bytes,
      RunInWorker(
          path,
          [work = std::move(work)](const std::string& p) -> absl::StatusOr<std::string> {
            ISODEX_ASSIGN_OR_RETURN(const nlohmann::json j, work(p));
            const std::vector<uint8_t> cbor = nlohmann::json::to_cbor(j);
            return std::string(cbor.begin(), cbor.end());
          },
          limits));
  nlohmann::json j = nlohmann::json::from_cbor(bytes, /*strict=*/true, /*allow_exceptions=*/false);
  if (j.is_discarded())
    return absl::DataLossError(absl::StrCat(path, ": worker sent damaged JSON"));
  return j;
}

namespace {

absl::StatusOr<PartRecord> RecordInWorker(const std::string& path,
                                          std::function<absl::StatusOr<PartRecord>()> work,
                                          const WorkerLimits& limits) {
  ISODEX_ASSIGN_OR_RETURN(
      const std::string bytes,
      RunInWorker(
          path,
          [work = std::move(work)](const std::string&) -> absl::StatusOr<std::string> {
            ISODEX_ASSIGN_OR_RETURN(const PartRecord record, work());
            return EncodeRecordWire(record);
          },
          limits));
  absl::StatusOr<PartRecord> record = DecodeRecordWire(bytes);
  if (!record.ok()) return absl::DataLossError(absl::StrCat(path, ": ", record.status().message()));
  return record;
}

}  // namespace

absl::StatusOr<PartRecord> DetectInWorker(const std::string& path, const SamplingOptions& sampling,
                                          const DetectOptions& detect, const WorkerLimits& limits) {
  return RecordInWorker(
      path, [&] { return DetectFile(path, sampling, detect); }, limits);
}

absl::StatusOr<PartRecord> SampleInWorker(const std::string& path, const SamplingOptions& sampling,
                                          const WorkerLimits& limits) {
  return RecordInWorker(
      path, [&] { return SampleFile(path, sampling); }, limits);
}

}  // namespace isodex::cli
