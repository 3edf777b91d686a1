// Inter-model similarity between two sampled parts (method.md section 9):
// the detection machinery with pairs (p in the query Q, p' in the
// candidate C). Votes Q -> C from pairs of matching curvature, grouped by
// consensus (votes whose transforms move Q's box alike), validated by
// region growing on both nets (Q onto C, then C back onto Q), giving per
// transform the matched patch pairs, the transform and its class, and the
// coverage of Q and of C. Pure computation over SampleNet.
#ifndef ISODEX_CORE_MODEL_MATCH_H_
#define ISODEX_CORE_MODEL_MATCH_H_

#include <cstdint>
#include <vector>

#include "core/face_votes.h"
#include "core/isometry.h"
#include "core/model_info.h"
#include "core/sample_net.h"
#include "core/validation.h"
#include "core/votes.h"

namespace isodex {

// A net rebuilt from its points alone (for nets read back from the store,
// which keeps per-point signatures but not links): `points` grouped by
// face (each point's face set), `spacing` the net's h. Grid links join
// each point to its up to 8 nearest points of its own face within
// 1.8 spacing; cross links join it to the nearest point of every other
// face within 1.2 spacing; all links are symmetric. face_first/face_count
// are filled for faces 0..max face; the pairing subset is up to
// `pairing_count` non-umbilic points (ChoosePairingSubset, `seed`).
SampleNet NetFromPoints(std::vector<SamplePoint> points, double spacing,
                        int32_t pairing_count, uint64_t seed = 1);

struct ModelMatchOptions {
  // Pairing points of the query (its net's pairing subset is used as it
  // is: build it with this many) and partners per point among all
  // non-umbilic points of the candidate.
  int32_t max_partners = 8;
  // Consensus: up to `hypotheses` votes (seeded) are tried as the
  // transform; a vote agrees with one when its transform moves each of
  // four points spanning the query (its centroid and three points half
  // the query's diagonal away) within agree_fraction * query diagonal of
  // where the hypothesis moves them (votes are a few degrees off).
  int32_t hypotheses = 1000;
  double agree_fraction = 0.06;
  // Transforms validated at most per handedness, most supported first,
  // and the fewest agreeing votes a transform needs.
  int32_t max_transforms = 6;
  int32_t min_votes = 6;
  // A growth that maps less than full_coverage of Q's area is refined
  // over all of Q and grown again (below).
  double full_coverage = 0.95;
  // The margin within which query/verification.cc takes a direct match
  // as good as an indirect one (the `mirrored` flag). Once a transform of
  // one handedness maps 1 - handedness_margin of Q's area (and at least
  // full_coverage), no other transform of either handedness can map more
  // than the margin more: the other hypotheses and alignments of that
  // handedness are not validated (a copy needs no second opinion;
  // partial matches still try them all). Settled any lower, the flag
  // would compare a hand's best with a lesser transform of the other; and
  // settled as soon as the flag could no longer change, copies would be
  // reported short of their coverage (an SOT-143's moved copy at 0.956
  // instead of 1.0, ranked below its twins). Costs 16% more verification
  // time on the generated family set (docs/performance.md).
  double handedness_margin = 0.01;
  // Which transforms to validate (a query that excludes mirror images
  // need not validate indirect ones), and whether to stop at the first
  // direct match that settles its handedness (an indirect one never
  // stops the search: a direct match may cover as much).
  bool direct = true;
  bool indirect = true;
  bool stop_at_full = false;
  // Whole-part queries (ours): also try the maps of Q's inertia frame onto
  // C's (core/model_match.cc, AlignmentHypotheses) for a handedness that no
  // voted transform covers, seeded from alignment_seeds points of Q. Off
  // for feature queries: a patch's frame is not the part's.
  bool alignment = false;
  int32_t alignment_seeds = 24;
  // Whole-part self-maps of Q in Q's own coordinates (its detected
  // symmetries that map most of it: query/verification.cc passes those of
  // at least 0.9 of the part). A match T of C composed with one, T * g, is
  // a match too, of the other handedness when g is indirect: it is tried
  // for a handedness that no transform has settled. A part with a mirror
  // plane gets its direct match onto its own mirror image this way when
  // neither the votes nor the alignments have it (a polarised axial
  // capacitor's direct votes gather at its 180-degree near-symmetry, and
  // its inertia frame is degenerate about its axis). Empty for feature
  // queries: a patch's symmetries are not the part's.
  std::vector<RigidTransform> query_symmetries;
  // Transforms that cannot change the answer are not validated: voted
  // ones after the first match, composed self-maps and alignments. Only a
  // hand's best coverage of Q matters to the answer, with the other hand's
  // best within handedness_margin (the `mirrored` flag): a direct
  // transform matters when it could map more of Q than max(best direct,
  // best indirect - margin), an indirect one more than max(best indirect,
  // best direct + margin). No transform maps more than all of Q, so a
  // handedness that must beat all of it (the indirect one once a direct
  // transform maps more than 1 - margin) is not searched at all. Before
  // any other such transform is grown, the area share of estimate_points
  // points of Q spread over its net that pass the growth's surface test
  // under it (the most a growth under it can reach) is taken as its
  // coverage; it is skipped when that estimate plus prune_slack is below
  // what it must beat. prune_slack 0 validates everything. Composed and
  // aligned transforms are refined already (a refined match composed with
  // a self-map, an alignment after its ICP), and a voted one, a few
  // degrees off, is estimated after the ICP a partial growth is refined by
  // (RefineByIcp), then grown as it is; the growth's refinement moves them
  // little, and the slack is for that and for the sample (400 points: a
  // standard error of about 0.01 at a coverage of 0.95). A test with
  // doubled tolerances instead saved half as much time on real vault parts
  // and changed the same one of 20 queries (scripts/similar-speed).
  double prune_slack = 0.05;
  int32_t estimate_points = 400;
  // The slack of a composed self-map (at most prune_slack). It is exact
  // already (a refined match composed with a detected symmetry, grown
  // without moving much), so only the sample's error is allowed for: about
  // 0.01 at 400 points. A body of revolution has tens of self-maps whose
  // compositions all map about what the match does: with prune_slack
  // each was grown (74% of a radial capacitor's query against its 20
  // nearest variants, docs/performance.md).
  double composed_prune_slack = 0.01;
  // Votes from pairs of planar faces of equal shape (core/face_votes.h),
  // from the faces of Q that hold no non-umbilic point: planes give the
  // pairing no point, so without them a part of planes gets no vote.
  // query/verification.cc turns them on for feature queries only.
  bool face_votes = true;
  FaceVoteOptions face_vote_options;
  VoteOptions votes;
  // The growths' options; exact cylinders on (their
  // `exact_surfaces`): the verification nets are thinned to ~3,000 points,
  // so a pin or a fillet is often narrower than their spacing.
  ValidationOptions validation = [] {
    ValidationOptions v;
    v.exact_surfaces = true;
    return v;
  }();
  uint64_t seed = 1;
};

// Faces of Q matched with faces of C (one connected group of the face
// correspondence graph of a patch pair).
struct FacePatchMatch {
  std::vector<int32_t> query_faces;      // sorted
  std::vector<int32_t> candidate_faces;  // sorted
};

// One validated transform Q -> C.
struct ModelMatch {
  RigidTransform transform;  // maps Q's patch onto C's, model units
  IsometryParams params;     // ClassifyIsometry (reference C's centroid)
  bool mirrored = false;     // det R < 0
  bool identity = false;     // within merge_tolerance of the identity
  double coverage_query = 0.0;      // matched area of Q / area of Q
  double coverage_candidate = 0.0;  // matched area of C / area of C
  double rms_deviation = 0.0;       // of the Q -> C correspondences
  int32_t votes = 0;                // agreeing votes
  std::vector<FacePatchMatch> matches;
  std::vector<int32_t> query_points, candidate_points;  // matched net points
};

struct ModelMatchResult {
  std::vector<ModelMatch> matches;  // by coverage sqrt(cq * cc), largest first
  int32_t vote_count = 0;
  // Transforms grown (voted, composed and aligned), and composed or aligned
  // ones not grown because they could not change the answer
  // (ModelMatchOptions::prune_slack).
  int32_t grown = 0;
  int32_t pruned = 0;
};

// Matches query net `q` (its pairing subset queries) against candidate net
// `c`. `q_info` / `c_info` give the centroids and diagonals (> 0). Point
// areas of both nets count for coverage. Deterministic.
ModelMatchResult MatchModels(const SampleNet& q, const ModelInfo& q_info,
                             const SampleNet& c, const ModelInfo& c_info,
                             const ModelMatchOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_CORE_MODEL_MATCH_H_
