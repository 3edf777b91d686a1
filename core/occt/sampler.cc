#include "core/occt/sampler.h"

#include <BRepAdaptor_Surface.hxx>
#include <BRepTools.hxx>
#include <BRepTopAdaptor_FClass2d.hxx>
#include <BRep_Tool.hxx>
#include <Geom2dAdaptor_Curve.hxx>
#include <Geom2d_Curve.hxx>
#include <Standard_ErrorHandler.hxx>
#include <Standard_Failure.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Edge.hxx>
#include <TopoDS_Face.hxx>
#include <gp_Pnt.hxx>
#include <gp_Pnt2d.hxx>
#include <gp_Vec.hxx>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/occt/boundary_sampler.h"
#include "core/signature.h"

namespace isodex {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

Vec3 ToVec(const gp_Pnt& p) { return Vec3(p.X(), p.Y(), p.Z()); }
Vec3 ToVec(const gp_Vec& v) { return Vec3(v.X(), v.Y(), v.Z()); }

// Cumulative 3-D length along one parameter direction, averaged over a few
// iso-lines of the other. Returns the parameter values of `samples`
// equally spaced stations and the longest iso-line length.
struct ArcProfile {
  std::vector<double> params;      // stations, ascending
  std::vector<double> cumulative;  // averaged cumulative length per station
  double longest = 0.0;
};

ArcProfile MeasureProfile(const BRepAdaptor_Surface& surf, bool along_u, double a0,
                          double a1, double b0, double b1, int stations, int lines) {
  ArcProfile p;
  p.params.resize(stations);
  p.cumulative.assign(stations, 0.0);
  for (int k = 0; k < stations; ++k) p.params[k] = a0 + (a1 - a0) * k / (stations - 1);
  for (int m = 0; m < lines; ++m) {
    const double b = b0 + (b1 - b0) * (m + 0.5) / lines;
    double length = 0.0;
    gp_Pnt prev = along_u ? surf.Value(p.params[0], b) : surf.Value(b, p.params[0]);
    for (int k = 1; k < stations; ++k) {
      const gp_Pnt cur = along_u ? surf.Value(p.params[k], b) : surf.Value(b, p.params[k]);
      length += prev.Distance(cur);
      p.cumulative[k] += length / lines;
      prev = cur;
    }
    p.longest = std::max(p.longest, length);
  }
  return p;
}

// n cell centres equally spaced in averaged arc length, and their widths in
// parameter space.
void CellCentres(const ArcProfile& p, int n, std::vector<double>* centres,
                 std::vector<double>* widths) {
  const double a0 = p.params.front(), a1 = p.params.back();
  const double total = p.cumulative.back();
  auto invert = [&](double s) {
    if (!(total > 0.0)) return a0 + (a1 - a0) * s;
    const double target = s * total;
    auto it = std::lower_bound(p.cumulative.begin(), p.cumulative.end(), target);
    if (it == p.cumulative.begin()) return a0;
    if (it == p.cumulative.end()) return a1;
    const size_t k = it - p.cumulative.begin();
    const double c0 = p.cumulative[k - 1], c1 = p.cumulative[k];
    const double f = c1 > c0 ? (target - c0) / (c1 - c0) : 0.0;
    return p.params[k - 1] + f * (p.params[k] - p.params[k - 1]);
  };
  centres->resize(n);
  widths->resize(n);
  std::vector<double> edges(n + 1);
  for (int i = 0; i <= n; ++i) edges[i] = invert(static_cast<double>(i) / n);
  for (int i = 0; i < n; ++i) {
    (*centres)[i] = invert((i + 0.5) / n);
    (*widths)[i] = edges[i + 1] - edges[i];
  }
}

struct Segment2d {
  double x0, y0, x1, y1;
};

// The face boundary in its parameter plane as line segments (every wire,
// seams twice), fine enough for the grid spacing.
std::vector<Segment2d> TrimPolygon(const TopoDS_Face& face, const BRepAdaptor_Surface& surf,
                                   double h) {
  std::vector<Segment2d> segments;
  for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
    const TopoDS_Edge& edge = TopoDS::Edge(ex.Current());
    double first = 0, last = 0;
    Handle(Geom2d_Curve) pcurve = BRep_Tool::CurveOnSurface(edge, face, first, last);
    if (pcurve.IsNull()) continue;
    Geom2dAdaptor_Curve curve(pcurve, first, last);
    int n = 1;
    if (curve.GetType() != GeomAbs_Line) {
      // Estimate the 3-D length from a coarse polyline, then sample at h/4.
      double length = 0.0;
      gp_Pnt prev;
      for (int k = 0; k <= 16; ++k) {
        const gp_Pnt2d uv = curve.Value(first + (last - first) * k / 16.0);
        const gp_Pnt p = surf.Value(uv.X(), uv.Y());
        if (k > 0) length += prev.Distance(p);
        prev = p;
      }
      n = std::clamp(static_cast<int>(std::ceil(length / (0.25 * h))), 16, 4096);
    }
    gp_Pnt2d prev = curve.Value(first);
    for (int k = 1; k <= n; ++k) {
      const gp_Pnt2d cur = curve.Value(first + (last - first) * k / n);
      segments.push_back({prev.X(), prev.Y(), cur.X(), cur.Y()});
      prev = cur;
    }
  }
  return segments;
}

// Marks the grid cells of row v that lie inside the polygon (even-odd rule).
// Returns false when the row crosses the boundary an odd number of times
// (an open or inconsistent boundary), leaving `inside` unspecified.
bool ClassifyRow(const std::vector<Segment2d>& segments, double v,
                 const std::vector<double>& us, std::vector<double>* crossings,
                 uint8_t* inside) {
  crossings->clear();
  for (const Segment2d& s : segments) {
    if ((s.y0 <= v && v < s.y1) || (s.y1 <= v && v < s.y0)) {
      const double f = (v - s.y0) / (s.y1 - s.y0);
      crossings->push_back(s.x0 + f * (s.x1 - s.x0));
    }
  }
  if (crossings->size() % 2 != 0) return false;
  std::sort(crossings->begin(), crossings->end());
  size_t c = 0;
  for (size_t i = 0; i < us.size(); ++i) {
    while (c < crossings->size() && (*crossings)[c] < us[i]) ++c;
    inside[i] = (c % 2) == 1;
  }
  return true;
}

FaceGrid SampleFace(const TopoDS_Face& face, const FaceInfo& info, double h,
                    const SamplingOptions& options, const SignatureOptions& sig,
                    SamplingStats* stats) {
  FaceGrid grid;
  grid.face = info.index;
  const auto t0 = Clock::now();
  BRepAdaptor_Surface surf(face, Standard_True);
  double u0, u1, v0, v1;
  BRepTools::UVBounds(face, u0, u1, v0, v1);
  if (!(u1 > u0) || !(v1 > v0)) return grid;

  // Coarse lengths first; finer profiles only where the face gets many cells.
  ArcProfile pu = MeasureProfile(surf, true, u0, u1, v0, v1, 17, 5);
  ArcProfile pv = MeasureProfile(surf, false, v0, v1, u0, u1, 17, 5);
  double face_h = h;
  auto count = [&](double length) {
    return std::max(1, static_cast<int>(std::ceil(length / face_h)));
  };
  int64_t nu = count(pu.longest), nv = count(pv.longest);
  if (nu * nv > options.max_cells_per_face) {
    face_h *= std::sqrt(static_cast<double>(nu * nv) / options.max_cells_per_face);
    nu = count(pu.longest);
    nv = count(pv.longest);
  }
  if (nu > 8) pu = MeasureProfile(surf, true, u0, u1, v0, v1,
                                  std::min<int>(257, 4 * nu + 1), 9);
  if (nv > 8) pv = MeasureProfile(surf, false, v0, v1, u0, u1,
                                  std::min<int>(257, 4 * nv + 1), 9);
  nu = count(pu.longest);
  nv = count(pv.longest);
  std::vector<double> us, uw, vs, vw;
  CellCentres(pu, nu, &us, &uw);
  CellCentres(pv, nv, &vs, &vw);
  const std::vector<Segment2d> polygon = TrimPolygon(face, surf, face_h);
  const auto t1 = Clock::now();

  grid.nu = static_cast<int32_t>(nu);
  grid.nv = static_cast<int32_t>(nv);
  grid.cells.resize(nu * nv);
  grid.inside.assign(nu * nv, 0);
  std::vector<double> crossings;
  std::unique_ptr<BRepTopAdaptor_FClass2d> classifier;
  for (int64_t j = 0; j < nv; ++j) {
    uint8_t* row = grid.inside.data() + j * nu;
    if (!ClassifyRow(polygon, vs[j], us, &crossings, row)) {
      if (!classifier) classifier = std::make_unique<BRepTopAdaptor_FClass2d>(face, 1e-9);
      for (int64_t i = 0; i < nu; ++i)
        row[i] = classifier->Perform(gp_Pnt2d(us[i], vs[j])) != TopAbs_OUT;
    }
    for (int64_t i = 0; i < nu; ++i) {
      if (!row[i]) continue;
      gp_Pnt p;
      gp_Vec d1u, d1v, d2u, d2v, d2uv;
      surf.D2(us[i], vs[j], p, d1u, d1v, d2u, d2v, d2uv);
      const SurfaceDerivatives d{ToVec(d1u), ToVec(d1v), ToVec(d2u), ToVec(d2uv),
                                 ToVec(d2v)};
      const PrincipalFrame f = ComputePrincipalFrame(d, info.reversed, sig);
      if (!f.valid) {
        row[i] = 0;  // singular point (a pole): no normal, no signature
        continue;
      }
      SamplePoint& s = grid.cells[j * nu + i];
      s.position = ToVec(p);
      s.normal = f.normal;
      s.t1 = f.t1;
      s.t2 = f.t2;
      s.k1 = f.k1;
      s.k2 = f.k2;
      s.umbilic = f.umbilic;
      s.face = info.index;
      s.oriented = info.oriented;
      s.u = us[i];
      s.v = vs[j];
      s.area = d.su.cross(d.sv).norm() * uw[i] * vw[j];
    }
  }
  // Scale cell areas so that the points of the face carry its exact area.
  double sum = 0.0;
  for (int64_t c = 0; c < nu * nv; ++c)
    if (grid.inside[c]) sum += grid.cells[c].area;
  if (sum > 0.0)
    for (int64_t c = 0; c < nu * nv; ++c)
      if (grid.inside[c]) grid.cells[c].area *= info.area / sum;
  const auto t2 = Clock::now();
  if (stats) {
    stats->grid_ms += Ms(t0, t1);
    stats->eval_ms += Ms(t1, t2);
    stats->cells += nu * nv;
  }
  return grid;
}

}  // namespace

absl::StatusOr<SampleNet> SampleModel(const BrepModel& model, const SamplingOptions& options,
                                      SamplingStats* stats) {
  const ModelInfo& info = model.info();
  SamplingStats local;
  if (!stats) stats = &local;
  if (options.spacing < 0.0 || !std::isfinite(options.spacing))
    return absl::InvalidArgumentError(absl::StrCat("spacing must be positive, got ",
                                                   options.spacing));
  if (options.spacing == 0.0 && options.target_points <= 0)
    return absl::InvalidArgumentError("target_points must be positive");
  const double h = options.spacing > 0.0
                       ? options.spacing
                       : std::sqrt(info.area / std::max(1, options.target_points));
  if (!(h > 0.0))
    return absl::InvalidArgumentError(absl::StrCat(info.path, ": the model has no area to sample"));
  SignatureOptions sig;
  sig.relative_umbilic = options.relative_umbilic;
  sig.absolute_umbilic = 1e-3 / info.diagonal;

  std::vector<FaceGrid> grids;
  grids.reserve(info.faces.size());
  for (const FaceInfo& fi : info.faces) {
    try {
      OCC_CATCH_SIGNALS
      grids.push_back(SampleFace(model.face(fi.index), fi, h, options, sig, stats));
    } catch (const Standard_Failure&) {
      ++stats->failed_faces;
      FaceGrid empty;
      empty.face = fi.index;
      grids.push_back(std::move(empty));
    }
  }
  if (stats->failed_faces == static_cast<int32_t>(info.faces.size()))
    return absl::InvalidArgumentError(
        absl::StrCat(info.path, ": OpenCASCADE failed to evaluate every face"));
  const auto t0 = Clock::now();
  SampleNet net = AssembleNet(grids, info.adjacency, h, options.link_radius * h);
  net.pairing = ChoosePairingSubset(net, options.pairing_samples, options.seed);
  const auto t1 = Clock::now();
  stats->link_ms += Ms(t0, t1);
  if (options.boundary) {
    BoundaryStats boundary;
    net.boundary = SampleBoundaries(model, net, h, &boundary);
    stats->boundary_ms += Ms(t1, Clock::now());
    stats->boundary_edges = boundary.edges;
  }
  return net;
}

}  // namespace isodex
