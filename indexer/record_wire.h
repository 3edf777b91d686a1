// The encoding of a PartRecord that a worker process sends to the indexer
// over a pipe. Both ends are the same build on the same host, so values
// are in host byte order and the format carries no version; it is never
// stored. Decoding checks every length against the bytes left, so a
// truncated or damaged message is an error, never a crash or a huge
// allocation.
#ifndef ISODEX_INDEXER_RECORD_WIRE_H_
#define ISODEX_INDEXER_RECORD_WIRE_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "storage/part_record.h"

namespace isodex {

// Every field of `record`, doubles bit for bit (and
// Detection::validation_truncated, which the store does not keep).
std::string EncodeRecordWire(const PartRecord& record);

// Inverse of EncodeRecordWire. DataLoss when the bytes end early, hold
// more than one record, or a count or enum value is impossible, or when
// the record fails CheckRecordRanges (storage/record_checks.h).
absl::StatusOr<PartRecord> DecodeRecordWire(std::string_view bytes);

}  // namespace isodex

#endif  // ISODEX_INDEXER_RECORD_WIRE_H_
