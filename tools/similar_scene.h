// What `--similar` pictures show (isodex report, render): each matched
// face in one colour, a function of where the face lies on the query, the
// same on the query and on every match; and the pose that shows each match
// beside the query in the query's orientation (a mirror image drawn as the
// query's mirror image), so moved, mirrored and re-exported copies read
// side by side.
#ifndef ISODEX_TOOLS_SIMILAR_SCENE_H_
#define ISODEX_TOOLS_SIMILAR_SCENE_H_

#include <nlohmann/json.hpp>
#include <vector>

#include "core/geometry.h"
#include "core/isometry.h"
#include "query/similar_search.h"
#include "tools/report_scene.h"

namespace isodex::cli {

// A colour that varies smoothly over `box`: hue along its longest side,
// lightness along the second, saturation along the third; never grey.
Rgb PositionColor(const Vec3& p, const Box3& box);

struct MatchColors {
  std::vector<Rgb> query;      // per query face: PositionColor of its centroid, or neutral
  std::vector<Rgb> candidate;  // per candidate face: the colour of its query face, or neutral
  int32_t matched_faces = 0;   // candidate faces coloured
};

// A candidate face corresponds to the query face whose centroid the match's
// transform maps nearest to its own, within this fraction of the query's
// diagonal; farther, it has no counterpart and stays neutral.
inline constexpr double kMatchTolerance = 0.01;

// The centroid and area of each face's triangles, by face index.
struct FacePoints {
  std::vector<Vec3> centroids;  // FaceCentroids
  std::vector<double> areas;    // mm^2
};
FacePoints FacePointsOf(const ModelMesh& mesh, const Vec3& fallback);

// The colours of match `r`: each candidate face of a matched patch pair
// corresponds to the query face whose centroid the match's transform maps
// nearest to its own (within kMatchTolerance; faces of about the same area
// first) and takes that face's PositionColor, as that query face does; a
// query face of a pair is also coloured when a candidate face of the pair
// answers it the same way.
// Faces without a counterpart stay neutral. `query_box` is the query's box.
MatchColors ColorMatch(const SimilarResult& r, const FacePoints& query, const Box3& query_box,
                       const FacePoints& candidate);

// The pose (candidate frame -> the query's frame) that shows the match:
// the inverse of the match's transform, followed, when that is a mirror
// (det < 0), by the mirror in the plane x = the query box's centre, so the
// candidate is moved rigidly and shows as the query's mirror image.
RigidTransform DisplayPose(const SimilarResult& r, const Box3& query_box);

// A 4x4 matrix, column-major (three.js Matrix4.fromArray).
nlohmann::json PoseJson(const RigidTransform& t);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_SIMILAR_SCENE_H_
