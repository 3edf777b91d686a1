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
#include "core/occt/tessellation.h"
#include "storage/part_record.h"

namespace isodex {

// Every field of `record`, doubles bit for bit (and
// Detection::validation_truncated, which the store does not keep).
std::string EncodeRecordWire(const PartRecord& record);

// Inverse of EncodeRecordWire. DataLoss when the bytes end early, hold
// more than one record, or a count or enum value is impossible, or when
// the record fails CheckRecordRanges (storage/record_checks.h).
absl::StatusOr<PartRecord> DecodeRecordWire(std::string_view bytes);

// A model's triangle meshes (core/occt/tessellation.h), for the pictures
// made from a model read in a worker (isodex report, export, render).
std::string EncodeMeshWire(const ModelMesh& mesh);
// Inverse of EncodeMeshWire. DataLoss as DecodeRecordWire, and unless the
// mesh has one face mesh per face of the model, in order (face_count of
// them, faces[i].face == i), each triangle on vertices of its face and one
// normal per vertex.
absl::StatusOr<ModelMesh> DecodeMeshWire(std::string_view bytes, int64_t face_count);

}  // namespace isodex

#endif  // ISODEX_INDEXER_RECORD_WIRE_H_
