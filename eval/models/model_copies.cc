#include "eval/models/model_copies.h"

#include <BRepBndLib.hxx>
#include <BRepGProp.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <Standard_ErrorHandler.hxx>
#include <Standard_Failure.hxx>
#include <TopExp.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Shape.hxx>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/status_macros.h"
#include "eval/models/model_writer.h"
#include "eval/models/shapes.h"
#include "indexer/sha256.h"

namespace isodex {
namespace {

namespace fs = std::filesystem;

// --- random isometries ---

Vec3 RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (;;) {
    const Vec3 v(g(rng), g(rng), g(rng));
    if (v.norm() > 1e-6) return v.normalized();
  }
}

// A rotation uniform over SO(3) about `center`, then a translation of
// length uniform in [0.5, 1.5] x `length` in a uniform direction.
RigidTransform RandomMotion(std::mt19937_64& rng, const Vec3& center, double length) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Quaterniond q;
  do {
    q = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng));
  } while (q.norm() < 1e-6);
  const Mat3 r = q.normalized().toRotationMatrix();
  const double shift = std::uniform_real_distribution<double>(0.5, 1.5)(rng) * length;
  const Vec3 d = shift * RandomUnit(rng);
  return {r, center + d - r * center};
}

// --- read-back checks ---

double SignedClosedVolume(const TopoDS_Shape& shape) {
  GProp_GProps props;
  BRepGProp::VolumeProperties(shape, props, /*OnlyClosed=*/Standard_True);
  return props.Mass();
}

std::vector<Vec3> VertexPositions(const TopoDS_Shape& shape) {
  TopTools_IndexedMapOfShape map;
  TopExp::MapShapes(shape, TopAbs_VERTEX, map);
  std::vector<Vec3> out;
  out.reserve(map.Extent());
  for (int i = 1; i <= map.Extent(); ++i) {
    const gp_Pnt p = BRep_Tool::Pnt(TopoDS::Vertex(map(i)));
    out.emplace_back(p.X(), p.Y(), p.Z());
  }
  return out;
}

// Points sorted by x, for the nearest point within a radius.
class PointsByX {
 public:
  explicit PointsByX(std::vector<Vec3> points) : points_(std::move(points)) {
    std::sort(points_.begin(), points_.end(),
              [](const Vec3& a, const Vec3& b) { return a.x() < b.x(); });
  }
  // Distance from q to the nearest point within `radius`; infinity if none.
  double Nearest(const Vec3& q, double radius) const {
    auto it = std::lower_bound(points_.begin(), points_.end(), q.x() - radius,
                               [](const Vec3& p, double x) { return p.x() < x; });
    double best = std::numeric_limits<double>::infinity();
    for (; it != points_.end() && it->x() <= q.x() + radius; ++it)
      best = std::min(best, (*it - q).norm());
    return best <= radius ? best : std::numeric_limits<double>::infinity();
  }

 private:
  std::vector<Vec3> points_;
};

std::string Percent(double fraction) { return absl::StrFormat("%.3g%%", 100.0 * fraction); }

absl::Status CheckFailed(const BrepModel& copy, const std::string& what) {
  return absl::InvalidArgumentError(
      absl::StrCat(copy.info().path, ": the copy does not match the original: ", what));
}

// --- writing ---

struct PlannedCopy {
  CopyKind kind;
  ModelFormat format;
  RigidTransform transform;
  std::string file;
};

std::vector<PlannedCopy> PlanCopies(const std::string& stem, ModelFormat format,
                                    const CopyMotions& motions, bool reexport) {
  const std::string ext(FormatExtension(format));
  const ModelFormat other = ReexportFormat(format);
  std::vector<PlannedCopy> plans = {
      {CopyKind::kMoved, format, motions.moved, absl::StrCat(stem, ".moved", ext)},
      {CopyKind::kMirrored, format, motions.mirrored, absl::StrCat(stem, ".mirrored", ext)}};
  if (reexport)
    plans.push_back({CopyKind::kReexported, other, RigidTransform{},
                     absl::StrCat(stem, ".reexport", Sv(FormatExtension(other)))});
  return plans;
}

absl::StatusOr<TopoDS_Shape> MovedShape(const BrepModel& original, const RigidTransform& t,
                                        const std::string& path) {
  if (t.rotation == Mat3::Identity() && t.translation.isZero()) return original.shape();
  try {
    OCC_CATCH_SIGNALS
    return shapes::Transformed(original.shape(), t);
  } catch (const Standard_Failure& e) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": OpenCASCADE failed to transform the shape: ", e.GetMessageString()));
  }
}

// Writes one planned copy, reads it back and checks it.
absl::StatusOr<ModelCopy> WriteCopy(const BrepModel& original, const PlannedCopy& plan,
                                    const fs::path& dir, const CopyOptions& options) {
  const std::string path = (dir / plan.file).string();
  ISODEX_ASSIGN_OR_RETURN(const TopoDS_Shape shape, MovedShape(original, plan.transform, path));
  ModelWriteOptions write_options;
  write_options.iges_brep = options.iges_brep;
  ISODEX_RETURN_IF_ERROR(WriteModelFile(shape, plan.format, path, write_options));
  absl::StatusOr<BrepModel> copy = BrepModel::Read(path);
  if (!copy.ok())
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": the copy does not read back: ", copy.status().message()));
  ISODEX_ASSIGN_OR_RETURN(const CopyCheck check,
                          CheckCopy(original, *copy, plan.transform, options));
  ModelCopy out;
  out.file = plan.file;
  out.kind = plan.kind;
  out.format = plan.format;
  out.transform = plan.transform;
  out.mirrored = plan.transform.rotation.determinant() < 0;
  ISODEX_ASSIGN_OR_RETURN(out.sha256, Sha256OfFile(path));
  out.face_count = copy->face_count();
  out.area = copy->info().area;
  out.check = check;
  return out;
}

absl::Status WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) return absl::UnavailableError(absl::StrCat(path, ": cannot write the file"));
  return absl::OkStatus();
}

std::string TruthFileName(const std::string& stem) { return stem + ".copies.json"; }

}  // namespace

uint64_t ModelSeed(uint64_t batch_seed, const std::string& model) {
  // FNV-1a of the file name, then a splitmix64 round with the batch seed.
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : fs::path(model).filename().string()) {
    h ^= c;
    h *= 1099511628211ull;
  }
  uint64_t z = h ^ (batch_seed + 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

CopyMotions RandomCopyMotions(uint64_t seed, const Vec3& center, double diagonal,
                              double scale) {
  std::mt19937_64 rng(seed);
  CopyMotions m;
  m.moved = RandomMotion(rng, center, scale * diagonal);
  // The mirror plane passes through the part's box: within a quarter
  // diagonal of its centre.
  const Vec3 n = RandomUnit(rng);
  const double offset = std::uniform_real_distribution<double>(-0.25, 0.25)(rng) * diagonal;
  const RigidTransform mirror = RigidTransform::Mirror(n, Vec3(center + offset * n));
  m.mirrored = RandomMotion(rng, center, scale * diagonal).Compose(mirror);
  return m;
}

ModelFormat ReexportFormat(ModelFormat format) {
  return format == ModelFormat::kStep ? ModelFormat::kIges : ModelFormat::kStep;
}

absl::StatusOr<CopyCheck> CheckCopy(const BrepModel& original, const BrepModel& copy,
                                    const RigidTransform& t, const CopyOptions& options) {
  const ModelInfo& a = original.info();
  const ModelInfo& b = copy.info();
  const double diagonal = a.diagonal;
  const double length_tol = options.length_tolerance * diagonal;
  CopyCheck check;
  // Topology and size: face count, area.
  if (b.faces.size() != a.faces.size())
    return CheckFailed(copy, absl::StrCat(b.faces.size(), " faces, the original has ",
                                          a.faces.size()));
  check.area_error = std::abs(b.area - a.area) / a.area;
  if (!(check.area_error <= options.area_tolerance))
    return CheckFailed(copy, absl::StrFormat("area %.6g mm^2, the original's %.6g (%s off, "
                                             "tolerance %s)",
                                             b.area, a.area, Percent(check.area_error),
                                             Percent(options.area_tolerance)));
  try {
    OCC_CATCH_SIGNALS
    // Orientation: the signed volume of the closed shells; a mirrored solid
    // whose faces point inward has the opposite sign.
    const double va = SignedClosedVolume(original.shape());
    if (std::abs(va) > 1e-9 * diagonal * diagonal * diagonal) {
      const double vb = SignedClosedVolume(copy.shape());
      check.volume_error = std::abs(vb - va) / std::abs(va);
      if (!(check.volume_error <= options.area_tolerance))
        return CheckFailed(copy, absl::StrFormat("volume of the closed shells %.6g mm^3, the "
                                                 "original's %.6g (%s off, tolerance %s)",
                                                 vb, va, Percent(check.volume_error),
                                                 Percent(options.area_tolerance)));
    }
    // Placement: the copy mapped back has the original's box.
    const Box3 box_a = shapes::OptimalBox(original.shape());
    const Box3 box_b = shapes::OptimalBox(shapes::Transformed(copy.shape(), t.Inverse()));
    check.bbox_error = std::max((box_b.min - box_a.min).cwiseAbs().maxCoeff(),
                                (box_b.max - box_a.max).cwiseAbs().maxCoeff()) /
                       diagonal;
    if (!(check.bbox_error <= options.length_tolerance))
      return CheckFailed(copy, absl::StrFormat("its box mapped back by the truth's inverse is "
                                               "%s of the diagonal off the original's "
                                               "(tolerance %s)",
                                               Percent(check.bbox_error),
                                               Percent(options.length_tolerance)));
    // Pointwise: every vertex of the original, mapped, is a vertex of the copy.
    const PointsByX copy_vertices(VertexPositions(copy.shape()));
    const std::vector<Vec3> vertices = VertexPositions(original.shape());
    int missing = 0;
    Vec3 first_missing = Vec3::Zero();
    for (const Vec3& v : vertices) {
      const double d = copy_vertices.Nearest(t.Apply(v), length_tol);
      if (std::isinf(d)) {
        if (missing++ == 0) first_missing = v;
        continue;
      }
      ++check.vertices;
      check.vertex_error = std::max(check.vertex_error, d / diagonal);
    }
    if (missing > 0)
      return CheckFailed(copy, absl::StrFormat("%d of the original's %d vertices, mapped by the "
                                               "truth, are not within %.3g mm of a vertex of the "
                                               "copy (the first: (%.6g, %.6g, %.6g))",
                                               missing, static_cast<int>(vertices.size()),
                                               length_tol, first_missing.x(), first_missing.y(),
                                               first_missing.z()));
  } catch (const Standard_Failure& e) {
    return CheckFailed(copy, absl::StrCat("OpenCASCADE failed while comparing: ",
                                          e.GetMessageString()));
  }
  return check;
}

absl::StatusOr<CopiesTruth> WriteCopiesOfModel(const std::string& model,
                                               const std::string& out_dir,
                                               const CopyOptions& options) {
  ISODEX_ASSIGN_OR_RETURN(const BrepModel original, BrepModel::Read(model));
  const ModelInfo& info = original.info();
  CopiesTruth truth;
  truth.source = model;
  ISODEX_ASSIGN_OR_RETURN(truth.source_sha256, Sha256OfFile(model));
  truth.source_format = info.format;
  truth.seed = ModelSeed(options.seed, model);
  truth.face_count = original.face_count();
  truth.area = info.area;
  truth.diagonal = info.diagonal;
  const std::string stem = fs::path(model).stem().string();
  const CopyMotions motions = RandomCopyMotions(truth.seed, info.bbox.Center(), info.diagonal,
                                                options.translation_scale);
  const fs::path dir(out_dir);
  // Each copy in turn; on the first failure, remove what this model wrote.
  for (const PlannedCopy& plan : PlanCopies(stem, info.format, motions, options.reexport)) {
    absl::StatusOr<ModelCopy> copy = WriteCopy(original, plan, dir, options);
    if (!copy.ok()) {
      std::error_code ec;
      for (const ModelCopy& written : truth.copies) fs::remove(dir / written.file, ec);
      fs::remove(dir / plan.file, ec);
      return copy.status();
    }
    truth.copies.push_back(*std::move(copy));
  }
  ISODEX_RETURN_IF_ERROR(WriteText((dir / TruthFileName(stem)).string(), CopiesTruthJson(truth)));
  return truth;
}

absl::StatusOr<std::vector<CopyOutcome>> WriteModelCopies(const std::vector<std::string>& models,
                                                          const std::string& out_dir,
                                                          const CopyOptions& options) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir))
    return absl::UnavailableError(absl::StrCat(out_dir, ": cannot create the output directory"));
  std::map<std::string, std::string> stems;  // stem -> the model that claimed it
  std::vector<CopyOutcome> outcomes;
  for (const std::string& model : models) {
    const auto start = std::chrono::steady_clock::now();
    CopyOutcome outcome;
    outcome.model = model;
    const std::string stem = fs::path(model).stem().string();
    auto [it, fresh] = stems.emplace(stem, model);
    if (!fresh) {
      outcome.status = absl::InvalidArgumentError(
          absl::StrCat(model, ": its outputs (", stem, ".*) would overwrite those of ",
                       it->second));
    } else if (absl::StatusOr<CopiesTruth> truth = WriteCopiesOfModel(model, out_dir, options);
               truth.ok()) {
      outcome.truth = *std::move(truth);
      outcome.truth_path = (fs::path(out_dir) / TruthFileName(stem)).string();
    } else {
      outcome.status = truth.status();
    }
    outcome.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    outcomes.push_back(std::move(outcome));
  }
  return outcomes;
}

}  // namespace isodex
