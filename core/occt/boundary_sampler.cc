#include "core/occt/boundary_sampler.h"

#include <BRepAdaptor_Curve.hxx>
#include <BRepAdaptor_Surface.hxx>
#include <BRep_Tool.hxx>
#include <GCPnts_AbscissaPoint.hxx>
#include <Geom2d_Curve.hxx>
#include <Standard_ErrorHandler.hxx>
#include <Standard_Failure.hxx>
#include <TopExp.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_IndexedDataMapOfShapeListOfShape.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Edge.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Vertex.hxx>
#include <gp_Pnt.hxx>
#include <gp_Pnt2d.hxx>
#include <gp_Vec.hxx>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "core/point_grid.h"

namespace isodex {
namespace {

Vec3 ToVec(const gp_Pnt& p) { return Vec3(p.X(), p.Y(), p.Z()); }
Vec3 ToVec(const gp_Vec& v) { return Vec3(v.X(), v.Y(), v.Z()); }

// Outward unit normal of `face` at (u, v), or zero when singular.
Vec3 FaceNormal(const BRepAdaptor_Surface& surf, bool reversed, double u, double v) {
  gp_Pnt p;
  gp_Vec su, sv;
  surf.D1(u, v, p, su, sv);
  Vec3 n = ToVec(su).cross(ToVec(sv));
  const double len = n.norm();
  if (!(len > 1e-300)) return Vec3::Zero();
  n /= len;
  return reversed ? Vec3(-n) : n;
}

// Nearest net point of face `face` to p, or -1.
int32_t HostOf(const SampleNet& net, const PointGrid& grid, int32_t face, const Vec3& p,
               double h, std::vector<int32_t>* scratch) {
  if (face < 0 || face >= static_cast<int32_t>(net.face_count.size()) ||
      net.face_count[face] == 0)
    return -1;
  grid.Within(p, 2.0 * h, scratch);
  int32_t best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (int32_t i : *scratch) {
    if (net.points[i].face != face) continue;
    const double d = (net.points[i].position - p).squaredNorm();
    if (d < best_d || (d == best_d && i < best)) best_d = d, best = i;
  }
  if (best >= 0) return best;
  const int32_t first = net.face_first[face], end = first + net.face_count[face];
  for (int32_t i = first; i < end; ++i) {
    const double d = (net.points[i].position - p).squaredNorm();
    if (d < best_d) best_d = d, best = i;
  }
  return best;
}

}  // namespace

std::vector<BoundarySample> SampleBoundaries(const BrepModel& model, const SampleNet& net,
                                             double spacing, BoundaryStats* stats) {
  BoundaryStats local;
  if (!stats) stats = &local;
  std::vector<BoundarySample> out;
  if (!(spacing > 0.0)) return out;
  const double h = spacing;
  const TopoDS_Shape& shape = model.shape();
  TopTools_IndexedMapOfShape face_map, edge_map;
  TopTools_IndexedDataMapOfShapeListOfShape edge_faces;
  try {
    OCC_CATCH_SIGNALS
    TopExp::MapShapes(shape, TopAbs_FACE, face_map);
    TopExp::MapShapes(shape, TopAbs_EDGE, edge_map);
    TopExp::MapShapesAndUniqueAncestors(shape, TopAbs_EDGE, TopAbs_FACE, edge_faces);
  } catch (const Standard_Failure&) {
    return out;
  }
  std::vector<Vec3> positions(net.points.size());
  for (size_t i = 0; i < net.points.size(); ++i) positions[i] = net.points[i].position;
  const PointGrid grid(positions, 2.0 * h);
  std::vector<int32_t> scratch;
  const std::vector<FaceInfo>& infos = model.info().faces;

  for (int32_t f = 0; f < model.face_count(); ++f) {
    const TopoDS_Face& face = model.face(f);
    const bool reversed = infos[f].reversed;
    std::unique_ptr<BRepAdaptor_Surface> surf;
    try {
      OCC_CATCH_SIGNALS
      surf = std::make_unique<BRepAdaptor_Surface>(face, Standard_False);
    } catch (const Standard_Failure&) {
      continue;
    }
    for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
      const TopoDS_Edge& edge = TopoDS::Edge(ex.Current());
      std::vector<BoundarySample> side;
      try {
        OCC_CATCH_SIGNALS
        if (BRep_Tool::Degenerated(edge) || !BRep_Tool::IsGeometric(edge)) continue;
        if (BRep_Tool::IsClosed(edge, face)) continue;  // a seam: not a boundary
        const int32_t edge_id = edge_map.FindIndex(edge) - 1;
        int32_t neighbour = -1;
        const int ei = edge_faces.FindIndex(edge);
        if (ei > 0) {
          for (TopTools_ListOfShape::Iterator it(edge_faces(ei)); it.More(); it.Next()) {
            const int id = face_map.FindIndex(it.Value()) - 1;
            if (id >= 0 && id != f) {
              neighbour = id;
              break;
            }
          }
        }
        double pf = 0, pl = 0;
        Handle(Geom2d_Curve) pcurve = BRep_Tool::CurveOnSurface(edge, face, pf, pl);
        if (pcurve.IsNull()) continue;
        Handle(Geom2d_Curve) ncurve;
        std::unique_ptr<BRepAdaptor_Surface> nsurf;
        bool nreversed = false;
        if (neighbour >= 0) {
          const TopoDS_Face& nface = model.face(neighbour);
          double nf = 0, nl = 0;
          ncurve = BRep_Tool::CurveOnSurface(edge, nface, nf, nl);
          if (!ncurve.IsNull()) nsurf = std::make_unique<BRepAdaptor_Surface>(nface, Standard_False);
          nreversed = infos[neighbour].reversed;
        }
        BRepAdaptor_Curve curve(edge);
        const double first = curve.FirstParameter(), last = curve.LastParameter();
        const double length = GCPnts_AbscissaPoint::Length(curve, first, last);
        if (!(length > 0.0)) continue;
        const bool closed =
            TopExp::FirstVertex(edge).IsSame(TopExp::LastVertex(edge)) ||
            curve.Value(first).Distance(curve.Value(last)) < 1e-7 * length;
        const int n = std::max(1, static_cast<int>(std::ceil(length / h)));
        // The edge as traversed in this face (the face on its left, seen
        // from outside: inward = normal x tangent).
        const double orient = edge.Orientation() == TopAbs_REVERSED ? -1.0 : 1.0;
        for (int k = 0; k < n; ++k) {
          const double s = (k + 0.5) * length / n;
          GCPnts_AbscissaPoint ap(curve, s, first);
          if (!ap.IsDone()) continue;
          const double t = ap.Parameter();
          gp_Pnt p;
          gp_Vec d1, d2;
          curve.D2(t, p, d1, d2);
          const Vec3 c1 = ToVec(d1), c2 = ToVec(d2);
          const double speed = c1.norm();
          if (!(speed > 1e-300)) continue;
          const Vec3 raw = c1 / speed;  // along increasing parameter
          const gp_Pnt2d uv = pcurve->Value(t);
          const Vec3 normal = FaceNormal(*surf, reversed, uv.X(), uv.Y());
          if (normal.isZero()) continue;
          Vec3 along = orient * raw;
          along -= along.dot(normal) * normal;
          if (!(along.norm() > 1e-9)) continue;
          along.normalize();
          BoundarySample b;
          b.position = ToVec(p);
          b.normal = normal;
          b.inward = normal.cross(along).normalized();
          const Vec3 kvec = (c2 - c2.dot(raw) * raw) / (speed * speed);
          b.geodesic_curvature = kvec.dot(b.inward);
          b.normal_curvature = kvec.dot(normal);
          if (nsurf) {
            const gp_Pnt2d nuv = ncurve->Value(t);
            const Vec3 nn = FaceNormal(*nsurf, nreversed, nuv.X(), nuv.Y());
            if (!nn.isZero()) {
              const double angle = std::acos(std::clamp(normal.dot(nn), -1.0, 1.0));
              b.dihedral = nn.dot(b.inward) > 0.0 ? -angle : angle;
            }
          }
          b.edge_length = length;
          if (closed) {
            b.end_distance = -1.0;
            b.tangent = along;
          } else {
            b.end_distance = std::min(s, length - s);
            // Away from the nearer end: the first vertex (in parameter
            // order) when s < L/2.
            Vec3 away = s <= 0.5 * length ? raw : Vec3(-raw);
            away -= away.dot(normal) * normal;
            b.tangent = away.normalized();
          }
          b.edge = edge_id;
          b.face = f;
          b.neighbour = neighbour;
          b.host = HostOf(net, grid, f, b.position, h, &scratch);
          side.push_back(b);
        }
      } catch (const Standard_Failure&) {
        ++stats->failed_edges;
        continue;
      }
      if (side.empty()) continue;
      // Safety net for inconsistent orientations (some IGES/STEP files): the
      // face's own points lie on the inward side. Flip the edge side's
      // frames when most hosts say otherwise.
      int votes = 0;
      for (const BoundarySample& b : side)
        if (b.host >= 0) {
          const double d = (net.points[b.host].position - b.position).dot(b.inward);
          votes += d > 0.0 ? 1 : (d < 0.0 ? -1 : 0);
        }
      if (votes < 0) {
        for (BoundarySample& b : side) {
          b.inward = -b.inward;
          b.geodesic_curvature = -b.geodesic_curvature;
          b.dihedral = -b.dihedral;
        }
      }
      ++stats->edges;
      out.insert(out.end(), side.begin(), side.end());
    }
  }
  return out;
}

}  // namespace isodex
