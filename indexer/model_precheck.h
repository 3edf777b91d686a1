// Cheap checks of a model file's text before OpenCASCADE reads it: counts
// and references the file cannot hold, and numbers no model holds, which
// make OpenCASCADE's readers allocate without bound, loop at the end of a
// truncated file or loop on extreme parameters (issue 15 item 12). Not a
// validator: a file that passes may still be refused by the reader; one
// that fails would not have read as a model. Pure code over bytes (the
// fuzz target calls it directly); PrecheckModelFile adds the reading.
#ifndef ISODEX_INDEXER_MODEL_PRECHECK_H_
#define ISODEX_INDEXER_MODEL_PRECHECK_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "core/model_info.h"

namespace isodex {

// A number whose magnitude is above this (or that is not finite) is
// refused: OpenCASCADE's own infinity is 2e100.
inline constexpr double kMaxModelNumber = 1e110;
// OpenCASCADE's largest B-spline degree (Geom_BSplineCurve::MaxDegree).
inline constexpr int kMaxBSplineDegree = 25;

// OK, or InvalidArgument "NAME: refused before reading: REASON" for
//  - any format: a number beyond kMaxModelNumber or not finite;
//  - BREP text (CASCADE Topology): a section (Locations, Curve2ds,
//    Curves, Polygon3D, PolygonOnTriangulations, Surfaces,
//    Triangulations, TShapes) missing, out of order, or declaring more
//    entries than the bytes after it can hold; a TShapes section whose
//    shapes are not the number declared (a truncated or damaged file); a
//    shape naming a location, curve, surface, polygon, triangulation or
//    sub-shape beyond its section's count, or an unknown representation;
//  - STEP: a B-spline curve or surface whose degree is outside
//    [1, kMaxBSplineDegree], whose knot multiplicities are not one per
//    knot, each in [1, degree + 1], adding up to at most the control
//    points + degree + 1, or whose control points are not a full grid.
// IGES and BREP binary files get the number check only.
absl::Status PrecheckModelBytes(std::string_view bytes, ModelFormat format, std::string_view name);

// Reads `path` and prechecks it in the format of its extension, as
// PrecheckModelBytes; OK for an unknown extension and for a path that is
// not a readable regular file (BrepModel::Read says why it refuses those).
absl::Status PrecheckModelFile(const std::string& path);

}  // namespace isodex

#endif  // ISODEX_INDEXER_MODEL_PRECHECK_H_
