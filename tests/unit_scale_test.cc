// Detection does not depend on the model's unit (issue 14 item 5): the same
// part scaled x0.01 and x100 gives the same whole-part point group and the
// same symmetries covering the part, with lengths scaled. (Smaller partial
// symmetries are not compared: a part scaled by 1 + 1e-7 already lists
// some others, so they follow the last bits of the coordinates, not the
// unit; see docs/method.md, "Units".)
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "core/detect.h"
#include "core/occt/brep_model.h"
#include "core/part_symmetry.h"
#include "eval/models/shapes.h"
#include "tests/util/sampled_shape.h"

namespace isodex {
namespace {

struct Detected {
  double diagonal = 0.0;
  Detection detection;
  PartSymmetry whole;
};

Detected DetectScaled(const TopoDS_Shape& shape, double factor) {
  Detected out;
  absl::StatusOr<testing::SampledShape> s =
      testing::SampleShape(shapes::Scaled(shape, factor), {}, "scaled");
  EXPECT_TRUE(s.ok()) << s.status();
  if (!s.ok()) return out;
  out.diagonal = s->model.info().diagonal;
  absl::StatusOr<Detection> d = DetectSymmetries(s->net, s->model.info(), DetectOptions{});
  EXPECT_TRUE(d.ok()) << d.status();
  if (!d.ok()) return out;
  out.detection = *std::move(d);
  out.whole = WholePartSymmetry(out.detection.symmetries, out.detection.groups, out.diagonal);
  return out;
}

// Symmetries covering at least this much of the part are compared.
constexpr double kMajor = 0.95;

class UnitScaleTest : public ::testing::TestWithParam<const char*> {};

TEST_P(UnitScaleTest, ScaledPartHasTheSameSymmetries) {
  const std::string path = GetParam();
  absl::StatusOr<BrepModel> model = BrepModel::Read(path);
  ASSERT_TRUE(model.ok()) << model.status();
  const Detected mm = DetectScaled(model->shape(), 1.0);
  // x0.001 takes the 50 mm screw to 0.05 mm, below any absolute floor.
  for (double factor : {0.001, 0.01, 100.0}) {
    const Detected scaled = DetectScaled(model->shape(), factor);
    // OpenCASCADE widens boxes by its tolerances (1e-7 mm and up): 1e-4.
    EXPECT_NEAR(scaled.diagonal, factor * mm.diagonal, 1e-4 * factor * mm.diagonal);
    EXPECT_EQ(scaled.whole.schoenflies, mm.whole.schoenflies) << path << " x" << factor;
    // Every symmetry covering kMajor of the part, at either scale, has one
    // of its class at the other, of the same coverage and shift (divided by
    // the scale). The small partial ones are not compared: they change with
    // the last bits of the coordinates (a part scaled by 1 + 1e-7 lists
    // some others), not with the unit.
    for (const auto& [from, to, unit] : {std::tuple(&mm, &scaled, factor),
                                         std::tuple(&scaled, &mm, 1.0 / factor)}) {
      for (const Symmetry& s : from->detection.symmetries) {
        if (s.coverage < kMajor) continue;
        bool found = false;
        for (const Symmetry& t : to->detection.symmetries)
          found = found || (t.params.cls == s.params.cls &&
                            std::abs(t.coverage - s.coverage) <= 0.02 &&
                            std::abs(t.params.translation.norm() -
                                     unit * s.params.translation.norm()) <=
                                1e-3 * to->diagonal);
        EXPECT_TRUE(found) << path << " x" << factor << ": no counterpart of a "
                           << IsometryClassName(s.params.cls) << " covering " << s.coverage;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Models, UnitScaleTest,
    ::testing::Values("/usr/share/opencascade/data/occ/Pump_Nut.brep",
                      "/usr/share/opencascade/data/step/screw.step",
                      ISODEX_SOURCE_DIR "/../shared/corpus/foxtrot-cube-hole.step"),
    [](const ::testing::TestParamInfo<const char*>& info) {
      std::string name = std::string(info.param).substr(std::string(info.param).rfind('/') + 1);
      for (char& c : name)
        if (!isalnum(static_cast<unsigned char>(c))) c = '_';
      return name;
    });

}  // namespace
}  // namespace isodex
