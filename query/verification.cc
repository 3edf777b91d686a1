#include "query/verification.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "core/model_match.h"
#include "core/pairing.h"

namespace isodex {
namespace {

// Identical parts first (1.0), then moved (0.99) and mirrored (0.985)
// copies, then partial matches in proportion to their coverage; a loose
// fit costs up to 5% (half of it at an RMS deviation of 1% of the net
// spacing: exact copies fit to ~1e-6 h, a cap deformed by 3% to ~1e-2 h).
// The coverage a match is ranked by: of the query for a feature query,
// of both parts otherwise.
double Coverage(const ModelMatch& m, bool feature_query) {
  return feature_query ? m.coverage_query : std::sqrt(m.coverage_query * m.coverage_candidate);
}

// Coverages that count as the same match (issue 14: within 1%,
// ModelMatchOptions::handedness_margin, which MatchModels searches to).
bool SameCoverage(double direct, double indirect, double margin) {
  return direct >= indirect - margin;
}

double Score(const ModelMatch& m, bool feature_query, double spacing) {
  const double cov = Coverage(m, feature_query);
  const double r = m.rms_deviation / std::max(0.01 * spacing, 1e-12);
  const double fit = 1.0 / (1.0 + r * r);
  double s = cov * (0.95 + 0.05 * fit);
  if (!m.identity) s *= 0.99;
  if (m.mirrored) s *= 0.995;
  return std::clamp(s, 0.0, 1.0);
}

// `chiral`: an indirect match that no direct match equals.
bool Admitted(bool chiral, MirroredMode mode) {
  switch (mode) {
    case MirroredMode::kInclude: return true;
    case MirroredMode::kExclude: return !chiral;
    case MirroredMode::kOnly: return chiral;
  }
  return true;
}

SimilarResult ResultOf(const ModelMatch& m, const std::string& cand_id, double score) {
  SimilarResult r;
  r.part_id = cand_id;
  r.score = score;
  r.cls = m.identity ? IsometryClass::kIdentity : m.params.cls;
  r.mirrored = m.mirrored;
  r.transform = m.transform;
  r.coverage_query = m.coverage_query;
  r.coverage_candidate = m.coverage_candidate;
  r.rms_deviation = m.rms_deviation;
  for (const FacePatchMatch& f : m.matches) r.matches.push_back({f.query_faces, f.candidate_faces});
  return r;
}

}  // namespace

absl::Status CheckFaces(const PartRecord& r, const std::vector<int32_t>& faces,
                        const std::string& name) {
  const int32_t n = static_cast<int32_t>(r.model.faces.size());
  for (int32_t f : faces)
    if (f < 0 || f >= n)
      return absl::InvalidArgumentError(absl::StrCat(
          "face ", f, " out of range: ", name, " has ", n, " faces",
          n > 0 ? absl::StrCat(" (0-", n - 1, ")") : std::string()));
  return absl::OkStatus();
}

std::vector<int32_t> DistinctFaces(std::vector<int32_t> faces) {
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  return faces;
}

// The query's net for verification: the prepared net of the whole part
// (restricted to `faces` when not empty) with its pairing subset.
SampleNet QueryNet(const PreparedNet& prepared, const std::vector<int32_t>& faces,
                   int32_t pairing_points) {
  if (faces.empty()) {
    SampleNet net = prepared.net;
    net.pairing = ChoosePairingSubset(net, pairing_points, 1);
    return net;
  }
  const std::set<int32_t> keep(faces.begin(), faces.end());
  std::vector<SamplePoint> points;
  for (const SamplePoint& p : prepared.net.points)
    if (keep.count(p.face)) points.push_back(p);
  return NetFromPoints(std::move(points), prepared.net.spacing, pairing_points);
}

ModelInfo QueryInfo(const ModelInfo& model, const SampleNet& net,
                    const std::vector<int32_t>& faces) {
  ModelInfo info = model;
  if (faces.empty()) return info;
  // A feature query: the selected faces are the model.
  Box3 box;
  Vec3 c = Vec3::Zero();
  double area = 0.0;
  for (const SamplePoint& p : net.points) {
    box.Add(p.position);
    c += p.area * p.position;
    area += p.area;
  }
  info.bbox = box;
  info.diagonal = box.Diagonal() > 0 ? box.Diagonal() : model.diagonal;
  info.area = area;
  info.centroid = area > 0 ? Vec3(c / area) : model.centroid;
  return info;
}

std::optional<SimilarResult> BestMatch(const SampleNet& qnet, const ModelInfo& qinfo,
                                       bool feature_query,
                                       const std::vector<RigidTransform>& self_maps,
                                       const std::string& cand_id, const SampleNet& cnet,
                                       const ModelInfo& cinfo, MirroredMode mode) {
  ModelMatchOptions mo;
  // Direct matches are validated in every mode: they decide whether an
  // indirect match is a chiral pair.
  mo.direct = true;
  mo.indirect = mode != MirroredMode::kExclude;
  // A direct copy outscores any mirror image of no more coverage.
  mo.stop_at_full = mode != MirroredMode::kOnly;
  mo.alignment = !feature_query;
  // Feature queries have no whole-part frame to align: their planar faces
  // vote instead (core/face_votes.h). Whole-part queries keep the pairing
  // and the alignments: with face votes too, the mirrored copies of two
  // parts with a mirror plane (CrankArm, a Wuerth standoff) lost their
  // direct match.
  mo.face_votes = feature_query;
  if (!feature_query) mo.query_symmetries = self_maps;
  const ModelMatchResult mr = MatchModels(qnet, qinfo, cnet, cinfo, mo);
  const double h = std::max(qnet.spacing, cnet.spacing);
  double direct_coverage = -1.0;
  for (const ModelMatch& m : mr.matches)
    if (!m.mirrored) direct_coverage = std::max(direct_coverage, Coverage(m, feature_query));
  std::optional<SimilarResult> best;
  for (const ModelMatch& m : mr.matches) {
    const bool chiral = m.mirrored && !SameCoverage(direct_coverage, Coverage(m, feature_query), mo.handedness_margin);
    // A mirror image that a motion matches as well is that motion's match.
    if (m.mirrored && !chiral) continue;
    if (!Admitted(chiral, mode)) continue;
    const double score = Score(m, feature_query, h);
    if (best && best->score >= score) continue;
    best = ResultOf(m, cand_id, score);
  }
  return best;
}

absl::StatusOr<std::optional<SimilarResult>> VerifyCandidate(const PartRecord& query,
                                                             const std::vector<int32_t>& faces,
                                                             const PartRecord& candidate,
                                                             MirroredMode mirrored,
                                                             const SimilarOptions& options) {
  if (absl::Status s = CheckFaces(query, faces, absl::StrCat("part '", query.part_id, "'"));
      !s.ok())
    return s;
  const std::vector<int32_t> f = DistinctFaces(faces);
  const std::shared_ptr<const PreparedNet> qprep = PrepareNet(query, options.max_verify_points);
  const SampleNet qnet = QueryNet(*qprep, f, options.query_pairing_points);
  const ModelInfo qinfo = QueryInfo(qprep->info, qnet, f);
  const std::shared_ptr<const PreparedNet> cprep = PrepareNet(candidate, options.max_verify_points);
  return BestMatch(qnet, qinfo, !f.empty(), qprep->self_maps, candidate.part_id, cprep->net,
                   cprep->info, mirrored);
}

}  // namespace isodex
