// What the store keeps about one part: the model metadata, the detection,
// the per-face sample-net signatures and the descriptors for inter-model
// queries (docs/schema.md). Plain values; no storage technology here.
#ifndef ISODEX_STORAGE_PART_RECORD_H_
#define ISODEX_STORAGE_PART_RECORD_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/detection.h"
#include "core/model_info.h"
#include "core/sample_net.h"

namespace isodex {

// Persistent values (stored as the names below): do not rename.
enum class PartStatus : int {
  kIndexed = 0,  // read and detected
  kFailed = 1,   // reading or detection failed; see PartRecord::error
};
// "indexed", "failed".
std::string_view PartStatusName(PartStatus s);
// Inverse of PartStatusName; false for an unknown name.
bool ParsePartStatus(std::string_view name, PartStatus* out);

// The compact signature of one net point, in float32 (what inter-model
// pairing needs: position and frame for the isometry of a pair, curvatures
// for matching). t2 = normal x t1.
struct StoredSignature {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // mm
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  Eigen::Vector3f t1 = Eigen::Vector3f::UnitX();
  float k1 = 0.0f, k2 = 0.0f;  // 1/mm, k1 >= k2, SamplePoint's sign rule
  bool umbilic = true;
  bool oriented = true;  // SamplePoint::oriented
};

// The signatures of the net points of one face, in net order.
struct FaceSignatures {
  int32_t face = -1;  // FaceInfo::index
  std::vector<StoredSignature> points;
};

// Converts a net's points to per-face signatures: one entry per face that
// has points, sorted by face, points in net order.
std::vector<FaceSignatures> SignaturesFromNet(const SampleNet& net);

// Descriptors for inter-model queries, filled by the inter-model stage and
// opaque here. Each kind has one fixed dimension across the store (checked
// by PartStore::Put); empty means "not computed".
struct PartDescriptors {
  std::vector<float> global;                 // one vector for the part
  std::vector<std::vector<float>> per_face;  // empty or one per face
};

struct PartRecord {
  std::string part_id;      // as given by the user; the key; not empty
  std::string source_path;  // the file the part was read from
  std::string sha256;       // lowercase hex of the file content
  std::string detector_version;
  PartStatus status = PartStatus::kIndexed;
  std::string error;            // why it failed; empty when indexed
  int64_t indexed_at_unix = 0;  // seconds since the epoch
  ModelInfo model;
  Detection detection;
  // Sorted by strictly increasing face, each face in [0, model.faces.size()).
  // The indexer stores the net verification uses (thinned, see
  // query/similar_search.h ThinRecordSignatures); the store keeps them
  // quantised (storage/record_codec.h, layout 2).
  std::vector<FaceSignatures> signatures;
  // The sample spacing (mm) of the net `signatures` hold when they were
  // thinned from the detected net; 0: they are the detected net
  // (detection.spacing).
  double signature_spacing = 0.0;
  PartDescriptors descriptors;
};

// The cheap part of a record: what listings show, without faces,
// detection and signatures.
struct PartSummary {
  // The store's key for this version of the part: unique over the store's
  // life, a new one on every Put (row ids of the vector indexes embed it).
  int64_t key = 0;
  std::string part_id, source_path, sha256, detector_version;
  PartStatus status = PartStatus::kIndexed;
  std::string error;
  int64_t indexed_at_unix = 0;
  ModelFormat format = ModelFormat::kBrep;
  std::string source_unit;
  double unit_to_mm = 1.0;
  Box3 bbox;
  double diagonal = 0.0;
  double area = 0.0;
  int32_t face_count = 0;
  int32_t symmetry_count = 0;
  int32_t group_count = 0;
  int64_t signature_count = 0;  // all stored net points of the part
};

// The summary of a full record: what GetSummary returns after Put(r)
// (key 0: the store assigns it).
PartSummary SummaryOf(const PartRecord& r);

}  // namespace isodex

#endif  // ISODEX_STORAGE_PART_RECORD_H_
