// Models with known symmetry for the report, export and render tests,
// written as .brep files, and the coarse detection options that keep the
// tests fast.
#ifndef ISODEX_TESTS_UTIL_REPORT_FIXTURES_H_
#define ISODEX_TESTS_UTIL_REPORT_FIXTURES_H_

#include <BRepTools.hxx>
#include <TopoDS_Shape.hxx>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "eval/models/shapes.h"
#include "tests/util/files.h"
#include "tools/picture_input.h"

namespace isodex::testing {

inline std::string WriteShape(const TopoDS_Shape& shape, const std::string& path) {
  BRepTools::Write(shape, path.c_str());
  return path;
}

// The mirror in the plane x = offset.
inline RigidTransform MirrorX(double offset) {
  return RigidTransform::Mirror(Vec3::UnitX(), offset);
}

// A free-form patch (asymmetric bumps) and its mirror image in x = 50: one
// reflection, face 0 <-> face 1 (the demo's freeform-mirror-pair).
inline TopoDS_Shape MirrorPair() {
  const TopoDS_Shape patch = shapes::FreeFormPatch(40, 30, 8, 7);
  return shapes::Compound({patch, shapes::Transformed(patch, MirrorX(50))});
}

// One free-form patch with seeded asymmetric bumps: no symmetry.
inline TopoDS_Shape AsymmetricPatch() { return shapes::FreeFormPatch(40, 30, 8, 11); }

// 100 free-form faces (different seeds) on a 10 x 10 grid.
inline TopoDS_Shape HundredFaces() {
  std::vector<TopoDS_Shape> faces;
  for (int i = 0; i < 100; ++i) {
    const RigidTransform t = RigidTransform::Translation(Vec3(45.0 * (i % 10), 35.0 * (i / 10), 0));
    faces.push_back(shapes::Transformed(shapes::FreeFormPatch(40, 30, 6, 100 + i), t));
  }
  return shapes::Compound(faces);
}

// Coarse, seeded detection (a few seconds for these models).
inline cli::PictureOptions FastOptions() {
  cli::PictureOptions o;
  o.sampling.target_points = 6000;
  o.sampling.pairing_samples = 1200;
  o.sampling.seed = 3;
  o.detect.seed = 3;
  return o;
}

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_REPORT_FIXTURES_H_
