// Inter-model similarity over a part store (method.md section 9): rank
// candidate parts by their pose-invariant descriptors (FLANN index files
// beside the store), then verify the best candidates with the detection
// machinery between two nets. Used by `isodex similar`, `isodex duplicates`
// and the gRPC FindSimilarParts call. No gRPC, SQL or OpenCASCADE type here.
//
// CONTRACT (shared by the similarity and gRPC work): the names below may
// gain fields and functions; existing ones keep their meaning.
#ifndef ISODEX_QUERY_SIMILAR_SEARCH_H_
#define ISODEX_QUERY_SIMILAR_SEARCH_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/isometry.h"
#include "core/sample_net.h"
#include "storage/part_record.h"
#include "storage/part_store.h"

namespace isodex {

enum class MirroredMode { kInclude, kExclude, kOnly };

struct SimilarQuery {
  // Exactly one of the two: a stored part, or a record made from a model
  // that is not in the store (SampleFile or DetectFile fills it; it is not added).
  std::string part_id;
  const PartRecord* uploaded = nullptr;
  // Empty: whole-part similarity. Otherwise a feature search: parts that
  // contain a patch like these faces of the query (indices as in inspect).
  std::vector<int32_t> faces;
  int32_t top_k = 10;        // results at most, >= 1
  double min_score = 0.0;    // in [0, 1]
  MirroredMode mirrored = MirroredMode::kInclude;
  // Only the descriptor ranking: SimilarResponse::ranked_part_ids and
  // ranked_distances are filled, nothing is verified, results stay empty.
  bool rank_only = false;
  // Candidates ranked by descriptor and then verified: 0 for
  // max(top_k, SimilarOptions::verify_candidates); otherwise this many
  // (at least top_k, at most 1000).
  int32_t candidates = 0;
  // Find gives up with DeadlineExceeded once this has passed: checked
  // after the ranking, and before each candidate is read and verified (one
  // candidate's verification is not interrupted). Default: none.
  std::chrono::system_clock::time_point deadline = std::chrono::system_clock::time_point::max();
};

// One matched patch pair: faces of the query <-> faces of the candidate.
struct FaceMatch {
  std::vector<int32_t> query_faces;      // sorted
  std::vector<int32_t> candidate_faces;  // sorted
};

struct SimilarResult {
  std::string part_id;
  int32_t rank = 0;          // 1-based
  double score = 0.0;        // in [0, 1]; identical parts score highest
  // IsometryClass of `transform`; kIdentity when the candidate is the
  // query's shape in the same pose.
  IsometryClass cls = IsometryClass::kIdentity;
  // A chiral (left/right-hand) pair: det(R) < 0 and no direct isometry
  // matches as well (coverage within 0.01). The mirror image of a part
  // with a mirror plane is a moved copy of it: not mirrored, and the
  // transform is then that motion.
  bool mirrored = false;
  RigidTransform transform;  // maps the query's matched patch onto the candidate's, mm
  double coverage_query = 0.0;
  double coverage_candidate = 0.0;
  double rms_deviation = 0.0;  // mm
  std::vector<FaceMatch> matches;
  double descriptor_distance = 0.0;  // from the candidate ranking
};

struct SimilarResponse {
  std::string query_part_id;  // empty for an uploaded model
  std::vector<int32_t> faces;
  std::vector<SimilarResult> results;  // by rank
  double rank_ms = 0.0, verify_ms = 0.0;
  // The candidates in descriptor order (before verification), with their
  // descriptor distances: what the ranking alone would answer.
  std::vector<std::string> ranked_part_ids;
  std::vector<double> ranked_distances;
};

// The verification net's size (SimilarOptions::max_verify_points) and
// what the indexer stores of each part's net (ThinRecordSignatures): a
// larger max_verify_points finds no more points than these in the store.
inline constexpr int32_t kStoredNetPoints = 3000;
// Thinning keeps at least min(this, its points) points of every face
// (FaceVoteOptions::min_points, what a planar face needs to vote with its
// frame), above kStoredNetPoints when a part has many small faces: a
// 1x40 pin header has 960 faces.
inline constexpr int32_t kThinnedFacePoints = 8;

struct SimilarOptions {
  // Candidates ranked by descriptor and then verified when the query does
  // not say (SimilarQuery::candidates): max(top_k, verify_candidates).
  int32_t verify_candidates = 5;
  // Pairing points of the query's net in verification (each queries its
  // best-matching partners among all non-umbilic points of the candidate).
  int32_t query_pairing_points = 800;
  // Face queries: nearest face descriptors looked up per query face.
  int32_t face_neighbours = 1024;
  // A descriptor index of more rows than approximate_above (0: none) is
  // searched approximately (VectorIndex::Knn's eps: each neighbour within
  // sqrt(1 + eps) of the true one's distance), the global descriptors with
  // approximate_global_eps, the face descriptors with approximate_face_eps;
  // below it, exactly. Measured at 1,000,000 generated parts
  // (docs/performance.md, "Ranking"): eps 1 halves the whole-part ranking's
  // time and keeps 99.95% of its exact candidates, but saves a fifth of a
  // face query's and keeps 95.5%, so face queries stay exact.
  int64_t approximate_above = 200000;
  float approximate_global_eps = 1.0f;
  float approximate_face_eps = 0.0f;
  // Nets used in verification have at most about this many points and
  // the per-face floor (0: all the stored points): a part stored with more
  // than 1.1 times as many and the floor is thinned (ThinnedNetFromRecord).
  int32_t max_verify_points = kStoredNetPoints;
  // Candidates verified at once (threads of one Find call; 1: in the
  // calling thread).
  int32_t verify_threads = 2;
  // Memory bound of the snapshot's cache of verification nets (rebuilt
  // from stored signatures, keyed by store key and content hash); 0: none.
  int64_t net_cache_bytes = int64_t{256} << 20;
};

// A snapshot of the store's descriptor indexes. Find is const and safe to
// call from many threads at once, each passing its own store connection
// (a PartStore is one connection, not thread-safe) for reading the query
// and candidate records. After the store changes, Open a new snapshot and
// swap it in (the server holds a shared_ptr<const SimilarSearch>).
class SimilarSearch {
 public:
  virtual ~SimilarSearch() = default;
  // NotFound for an unknown query part (the message names it);
  // InvalidArgument for a face index out of range, a bad top_k or
  // min_score, or neither/both of part_id and uploaded; DeadlineExceeded
  // past query.deadline. Candidate records are read one at a time, when
  // their verification starts (at most verify_threads held at once).
  virtual absl::StatusOr<SimilarResponse> Find(const SimilarQuery& query,
                                                PartStore& store) const = 0;
};

// Opens (and brings in step, rebuilding when stale) the index files of the
// store at `db_path`, reading `store` only during the call.
absl::StatusOr<std::unique_ptr<SimilarSearch>> OpenSimilarSearch(
    PartStore& store, const std::string& db_path, const SimilarOptions& options = {});

// --- Added for verification, duplicates and benchmarks ---

// The net of a stored part rebuilt from its signatures (NetFromPoints,
// spacing from its detection, each point standing for its face's area over
// the face's point count), restricted to `faces` when not empty, with up to
// `pairing_points` pairing points.
SampleNet NetFromRecord(const PartRecord& record, const std::vector<int32_t>& faces,
                        int32_t pairing_points);

// NetFromRecord with at most about `max_points` points (0, or a record of
// at most 1.1 max_points: all of them): each face's points thinned by a seeded greedy
// Poisson-disk pass (points taken in a seeded random order, each kept when
// no kept point of its face lies within a radius r; r chosen for the whole
// part so that about max_points remain), each kept point standing for its
// face's area over the face's kept count, the spacing scaled by
// sqrt(stored points / kept points). Then every face with fewer than
// min(kThinnedFacePoints, its points) is topped up with its points
// farthest from those kept (farthest-point order), so a part of many small
// faces keeps more than max_points (a record within 1.1 max_points plus
// that floor is taken as it is); the spacing is that of the disk pass.
SampleNet ThinnedNetFromRecord(const PartRecord& record, const std::vector<int32_t>& faces,
                               int32_t pairing_points, int32_t max_points, uint64_t seed = 1);

// Replaces the record's signatures by the net ThinnedNetFromRecord(record,
// {}, 0, max_points, seed) verifies with, and sets signature_spacing to its
// spacing, so that the thinned net rebuilt from the stored record is that
// net (what the indexer stores: kStoredNetPoints). A record of at most 1.1
// max_points and the per-face floor is left as it is.
void ThinRecordSignatures(PartRecord* record, int32_t max_points, uint64_t seed = 1);

// The descriptors of a record computed from its stored signatures
// (core/descriptors.h); the same as the indexer stores.
PartDescriptors DescriptorsFromRecord(const PartRecord& record);

// Verifies one candidate against the query (faces: empty for the whole
// part) and returns its best match admitted by `mirrored`, scored, with
// rank 0 and descriptor_distance 0; nullopt when nothing validates.
// InvalidArgument for a face out of range.
absl::StatusOr<std::optional<SimilarResult>> VerifyCandidate(
    const PartRecord& query, const std::vector<int32_t>& faces, const PartRecord& candidate,
    MirroredMode mirrored, const SimilarOptions& options = {});

struct DuplicateOptions {
  // Both coverages must reach this for two parts to be near-identical.
  double min_coverage = 0.98;
  // Pairs verified: each part with its nearest `neighbours` parts by
  // global descriptor within max_descriptor_distance.
  int32_t neighbours = 8;
  double max_descriptor_distance = 0.3;
  SimilarOptions similar;
};

struct DuplicateMember {
  std::string part_id;
  // Relative to the group's first member: its isometry onto this part.
  bool mirrored = false;
  IsometryClass cls = IsometryClass::kIdentity;
  double coverage = 0.0;  // min of the two coverages with the first member
                          // (or with the member it was matched to)
};

struct DuplicateGroup {
  std::vector<DuplicateMember> members;  // the first: the smallest part id
};

// Groups of near-identical parts (mirror images included, flagged): the
// connected components of the verified near-identical pairs, groups of
// two or more, sorted by their first part id.
absl::StatusOr<std::vector<DuplicateGroup>> FindDuplicates(PartStore& store,
                                                           const std::string& db_path,
                                                           const DuplicateOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_QUERY_SIMILAR_SEARCH_H_
