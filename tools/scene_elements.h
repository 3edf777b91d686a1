// The geometry of the symmetry elements a picture draws, as plain values:
// mirror planes as polygons cut to the part's box, rotation axes as
// segments through it, translations as arrows. Shared by the report scene
// (tools/report_scene.h) and the overview's ranking (tools/report_overview.h).
#ifndef ISODEX_TOOLS_SCENE_ELEMENTS_H_
#define ISODEX_TOOLS_SCENE_ELEMENTS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/geometry.h"

namespace isodex::cli {

struct SceneElement {
  enum class Kind { kPlane, kAxis, kArrow };
  Kind kind = Kind::kAxis;
  // kPlane: the convex polygon where the plane cuts the part's box (grown
  // by the margin of PlaneInBox), 3 to 6 corners in order; empty when the
  // plane misses the box.
  std::vector<Vec3> corners;
  Vec3 from = Vec3::Zero();  // kAxis: one end; kArrow: the tail
  Vec3 to = Vec3::Zero();    // kAxis: the other end; kArrow: the head
  // The text drawn beside the element ("C4 (90°)", "mirror"); empty: none.
  std::string label;
};

// `box` grown by `margin` (mm) on every side.
Box3 Grown(const Box3& box, double margin);

// The plane through `point` with normal `normal` cut to `box` grown by
// kPlaneMargin of the box's diagonal: the part's box, with a margin that
// keeps the outline off the faces lying in the box's sides.
inline constexpr double kPlaneMargin = 0.03;
SceneElement PlaneInBox(const Box3& box, const Vec3& point, const Vec3& normal,
                        const std::string& label = "");

// The axis cut to `box` grown by kAxisMargin of its diagonal (an axis that
// misses that box: the segment beside it as long as the box is along it,
// 15% more on each side), labelled `label` at its `to` end.
inline constexpr double kAxisMargin = 0.12;
SceneElement AxisLine(const Box3& box, const Vec3& point, const Vec3& direction,
                      const std::string& label);

SceneElement Arrow(const Vec3& from, const Vec3& to, const std::string& label = "");

// "C4 (90°)" when the angle is 360/n (n <= 64), else "167.6°".
std::string RotationLabel(double angle);
// "C4" when the angle is 360/n, else "167.6°".
std::string ShortRotationLabel(double angle);

// Whether the two would be drawn on top of each other: same kind; planes
// with parallel normals (within `angle_deg`) at most `length_tol` apart;
// axes parallel and at most `length_tol` apart; arrows with both ends
// within `length_tol`.
bool SameElement(const SceneElement& a, const SceneElement& b, double length_tol,
                 double angle_deg);

// {"kind": "plane"|"axis"|"arrow", "corners" | "from", "to", "label"}.
nlohmann::json ElementJson(const SceneElement& e);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_SCENE_ELEMENTS_H_
