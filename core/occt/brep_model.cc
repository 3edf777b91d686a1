#include "core/occt/brep_model.h"

#include <BRepAdaptor_Curve.hxx>
#include <BRepAdaptor_Surface.hxx>
#include <BRep_Tool.hxx>
#include <BRepBuilderAPI_Sewing.hxx>
#include <BRepBndLib.hxx>
#include <BRepCheck_Shell.hxx>
#include <BRepCheck_Status.hxx>
#include <BRepGProp.hxx>
#include <BRepTools.hxx>
#include <BRep_Builder.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <IGESControl_Reader.hxx>
#include <IGESData_GlobalSection.hxx>
#include <IGESData_IGESModel.hxx>
#include <TCollection_HAsciiString.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <OSD.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_ErrorHandler.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_SequenceOfAsciiString.hxx>
#include <TopExp.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_IndexedDataMapOfShapeListOfShape.hxx>
#include <TopTools_IndexedMapOfShape.hxx>
#include <TopTools_ListOfShape.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shell.hxx>
#include <TopoDS_Edge.hxx>
#include <TopoDS_Shape.hxx>
#include <gp_Circ.hxx>
#include <gp_Cone.hxx>
#include <gp_Cylinder.hxx>
#include <gp_Pln.hxx>
#include <gp_Sphere.hxx>
#include <gp_Torus.hxx>
#include <gp_Lin.hxx>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace isodex {

struct BrepModel::Data {
  TopoDS_Shape shape;
  std::vector<TopoDS_Face> faces;
  ModelInfo info;
};

namespace {

namespace fs = std::filesystem;

void QuietOcct() {
  static std::once_flag once;
  std::call_once(once, [] {
    // OpenCASCADE prints warnings of its readers to stdout; our commands
    // print JSON there. Keep its messenger silent.
    Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_Printer));
    // Turn hardware signals inside OpenCASCADE into exceptions where no
    // other handler is installed.
    OSD::SetSignal(OSD_SignalMode_SetUnhandled, Standard_False);
  });
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return s;
}

// Recognises the format from the first bytes of the file.
std::optional<ModelFormat> FormatFromContent(const std::string& head) {
  size_t start = 0;
  if (head.compare(0, 3, "\xEF\xBB\xBF") == 0) start = 3;  // UTF-8 BOM
  while (start < head.size() && std::isspace(static_cast<unsigned char>(head[start])))
    ++start;
  const std::string_view h(head.data() + start, head.size() - start);
  if (h.substr(0, 12) == "ISO-10303-21") return ModelFormat::kStep;
  if (h.substr(0, 16) == "CASCADE Topology" || h.substr(0, 19) == "DBRep_DrawableShape")
    return ModelFormat::kBrep;
  // IGES: fixed 80-column records, section letter in column 73 ('S' first).
  const size_t eol = head.find_first_of("\r\n");
  const std::string first = head.substr(0, eol);
  if (first.size() >= 73 && (first[72] == 'S' || first[72] == 'G')) return ModelFormat::kIges;
  return std::nullopt;
}

std::string LastNonBlankLine(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  const std::streamoff take = std::min<std::streamoff>(size, 4096);
  in.seekg(size - take);
  std::string tail(static_cast<size_t>(take), '\0');
  in.read(tail.data(), take);
  while (!tail.empty() && std::isspace(static_cast<unsigned char>(tail.back()))) tail.pop_back();
  const size_t nl = tail.find_last_of("\r\n");
  return nl == std::string::npos ? tail : tail.substr(nl + 1);
}

double UnitToMm(std::string unit) {
  unit = Lower(unit);
  if (unit == "mm" || unit == "millimetre" || unit == "millimeter") return 1.0;
  if (unit == "m" || unit == "metre" || unit == "meter") return 1000.0;
  if (unit == "cm" || unit == "centimetre" || unit == "centimeter") return 10.0;
  if (unit == "in" || unit == "inch") return 25.4;
  if (unit == "ft" || unit == "foot") return 304.8;
  if (unit == "um" || unit == "micron" || unit == "micrometre") return 1e-3;
  if (unit == "km") return 1e6;
  if (unit == "mil") return 0.0254;
  return 1.0;
}

absl::Status Error(const std::string& path, const std::string& reason) {
  return absl::InvalidArgumentError(absl::StrCat(path, ": ", reason));
}

absl::StatusOr<TopoDS_Shape> ReadStep(const std::string& path, std::string* unit) {
  STEPControl_Reader reader;
  Interface_Static::SetCVal("xstep.cascade.unit", "MM");
  const IFSelect_ReturnStatus status = reader.ReadFile(path.c_str());
  if (status != IFSelect_RetDone)
    return Error(path, "not a readable STEP file (the STEP reader rejected its content)");
  TColStd_SequenceOfAsciiString lengths, angles, solids;
  reader.FileUnits(lengths, angles, solids);
  *unit = lengths.IsEmpty() ? "mm" : Lower(lengths.First().ToCString());
  if (reader.TransferRoots() == 0)
    return Error(path, "the STEP file holds no shape that could be transferred");
  return reader.OneShape();
}

absl::StatusOr<TopoDS_Shape> ReadIges(const std::string& path, std::string* unit) {
  IGESControl_Reader reader;
  Interface_Static::SetCVal("xstep.cascade.unit", "MM");
  const IFSelect_ReturnStatus status = reader.ReadFile(path.c_str());
  if (status != IFSelect_RetDone)
    return Error(path, "not a readable IGES file (the IGES reader rejected its content)");
  Handle(IGESData_IGESModel) igs = reader.IGESModel();
  if (!igs.IsNull() && !igs->GlobalSection().UnitName().IsNull())
    *unit = Lower(igs->GlobalSection().UnitName()->ToCString());
  reader.SetReadVisible(Standard_True);
  if (reader.TransferRoots() == 0)
    return Error(path, "the IGES file holds no shape that could be transferred");
  return reader.OneShape();
}

absl::StatusOr<TopoDS_Shape> ReadBrep(const std::string& path) {
  TopoDS_Shape shape;
  BRep_Builder builder;
  if (!BRepTools::Read(shape, path.c_str(), builder) || shape.IsNull())
    return Error(path, "not a readable OpenCASCADE BREP file");
  return shape;
}

SurfaceType ToSurfaceType(GeomAbs_SurfaceType t) {
  switch (t) {
    case GeomAbs_Plane: return SurfaceType::kPlane;
    case GeomAbs_Cylinder: return SurfaceType::kCylinder;
    case GeomAbs_Cone: return SurfaceType::kCone;
    case GeomAbs_Sphere: return SurfaceType::kSphere;
    case GeomAbs_Torus: return SurfaceType::kTorus;
    case GeomAbs_BezierSurface: return SurfaceType::kBezier;
    case GeomAbs_BSplineSurface: return SurfaceType::kBSpline;
    case GeomAbs_SurfaceOfRevolution: return SurfaceType::kRevolution;
    case GeomAbs_SurfaceOfExtrusion: return SurfaceType::kExtrusion;
    case GeomAbs_OffsetSurface: return SurfaceType::kOffset;
    default: return SurfaceType::kOther;
  }
}

Box3 ToBox(const Bnd_Box& b) {
  Box3 box;
  if (b.IsVoid()) return box;
  double x0, y0, z0, x1, y1, z1;
  b.Get(x0, y0, z0, x1, y1, z1);
  box.Add(Vec3(x0, y0, z0));
  box.Add(Vec3(x1, y1, z1));
  return box;
}


Vec3 ToVec(const gp_XYZ& p) { return Vec3(p.X(), p.Y(), p.Z()); }
Vec3 ToVec(const gp_Pnt& p) { return Vec3(p.X(), p.Y(), p.Z()); }
Vec3 ToVec(const gp_Dir& d) { return Vec3(d.X(), d.Y(), d.Z()); }

// Tolerances of the exact-geometry tests of continuous invariance.
struct InvarianceTolerance {
  double length = 0.0;  // mm
  double cos_parallel = std::cos(1e-3);
  double sin_perpendicular = std::sin(1e-3);
};

bool Parallel(const Vec3& a, const Vec3& b, const InvarianceTolerance& tol) {
  return std::abs(a.dot(b)) >= tol.cos_parallel;
}

double LineDistance(const Vec3& x, const Vec3& point, const Vec3& direction) {
  return (x - point).cross(direction).norm();
}

// Sample points of an edge (ends included).
std::vector<Vec3> EdgePoints(const BRepAdaptor_Curve& c, int n = 7) {
  std::vector<Vec3> out;
  const double t0 = c.FirstParameter(), t1 = c.LastParameter();
  for (int i = 0; i < n; ++i) out.push_back(ToVec(c.Value(t0 + (t1 - t0) * i / (n - 1))));
  return out;
}

// How an edge of a face lies relative to an axis of revolution.
enum class EdgeKind { kInvariant, kMeridian, kOther };

EdgeKind EdgeAgainstAxis(const TopoDS_Edge& edge, const TopoDS_Face& face, const Vec3& point,
                         const Vec3& direction, const InvarianceTolerance& tol) {
  if (BRep_Tool::Degenerated(edge)) return EdgeKind::kInvariant;
  if (BRep_Tool::IsClosed(edge, face)) return EdgeKind::kInvariant;  // a seam
  const BRepAdaptor_Curve c(edge);
  if (c.GetType() == GeomAbs_Circle) {
    const gp_Circ circ = c.Circle();
    if (Parallel(ToVec(circ.Axis().Direction()), direction, tol) &&
        LineDistance(ToVec(circ.Location()), point, direction) <= tol.length)
      return EdgeKind::kInvariant;
    return EdgeKind::kOther;
  }
  // A meridian: every point in one half-plane bounded by the axis.
  Vec3 radial_ref = Vec3::Zero();
  for (const Vec3& p : EdgePoints(c)) {
    Vec3 r = p - point;
    r -= r.dot(direction) * direction;
    if (r.norm() <= tol.length) continue;  // on the axis
    if (radial_ref.isZero()) {
      radial_ref = r.normalized();
      continue;
    }
    if (r.normalized().dot(radial_ref) < tol.cos_parallel) return EdgeKind::kOther;
  }
  return EdgeKind::kMeridian;
}

// Whether every edge of the face is a line along d or lies in one plane
// normal to d.
bool PrismAlong(const TopoDS_Face& face, const Vec3& d, const InvarianceTolerance& tol) {
  for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
    const TopoDS_Edge& edge = TopoDS::Edge(ex.Current());
    if (BRep_Tool::Degenerated(edge)) continue;
    const BRepAdaptor_Curve c(edge);
    if (c.GetType() == GeomAbs_Line && Parallel(ToVec(c.Line().Direction()), d, tol)) continue;
    const std::vector<Vec3> points = EdgePoints(c);
    double lo = 1e300, hi = -1e300;
    for (const Vec3& p : points) {
      lo = std::min(lo, p.dot(d));
      hi = std::max(hi, p.dot(d));
    }
    if (hi - lo > tol.length) return false;
  }
  return true;
}

void AddDirection(const Vec3& d, std::vector<Vec3>* out, const InvarianceTolerance& tol) {
  for (const Vec3& e : *out)
    if (Parallel(e, d, tol)) return;
  out->push_back(d.normalized());
}

// Fills the continuous-invariance fields of every face (see FaceInfo).
// `edge_faces` maps edges to the faces that share them.
void AnalyseInvariance(const TopTools_IndexedMapOfShape& face_map,
                       const TopTools_IndexedDataMapOfShapeListOfShape& edge_faces,
                       ModelInfo* info) {
  InvarianceTolerance tol;
  // Relative to the part only (issue 14: the unit must not matter).
  tol.length = info->diagonal > 0 ? 1e-5 * info->diagonal : 1e-6;
  const int n = face_map.Extent();
  // Per face: the faces across its meridian edges (-1: a meridian edge on
  // the model's border).
  std::vector<std::vector<int32_t>> across(n);
  std::vector<uint8_t> candidate(n, 0);
  for (int i = 0; i < n; ++i) {
    const TopoDS_Face& face = TopoDS::Face(face_map(i + 1));
    FaceInfo& fi = info->faces[i];
    const BRepAdaptor_Surface s(face, Standard_False);
    bool has_axis = false;
    switch (s.GetType()) {
      case GeomAbs_Cylinder: {
        const gp_Ax1 a = s.Cylinder().Axis();
        fi.axis_point = ToVec(a.Location());
        fi.axis_direction = ToVec(a.Direction());
        fi.revolution_surface = fi.extrusion_surface = has_axis = true;
        fi.extrusion_direction = fi.axis_direction;
        AddDirection(fi.axis_direction, &fi.prism_directions, tol);
        break;
      }
      case GeomAbs_Cone: {
        const gp_Ax1 a = s.Cone().Axis();
        fi.axis_point = ToVec(a.Location());
        fi.axis_direction = ToVec(a.Direction());
        fi.revolution_surface = has_axis = true;
        break;
      }
      case GeomAbs_Torus: {
        const gp_Ax1 a = s.Torus().Axis();
        fi.axis_point = ToVec(a.Location());
        fi.axis_direction = ToVec(a.Direction());
        fi.revolution_surface = has_axis = true;
        break;
      }
      case GeomAbs_SurfaceOfRevolution: {
        const gp_Ax1 a = s.AxeOfRevolution();
        fi.axis_point = ToVec(a.Location());
        fi.axis_direction = ToVec(a.Direction());
        fi.revolution_surface = has_axis = true;
        break;
      }
      case GeomAbs_Sphere: {
        // Any line through the centre is an axis: take the one of its
        // circle edges, if any, else the sphere's own.
        const gp_Sphere sphere = s.Sphere();
        fi.axis_point = ToVec(sphere.Location());
        fi.axis_direction = ToVec(sphere.Position().Direction());
        for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
          const TopoDS_Edge& edge = TopoDS::Edge(ex.Current());
          if (BRep_Tool::Degenerated(edge)) continue;
          const BRepAdaptor_Curve c(edge);
          if (c.GetType() != GeomAbs_Circle) continue;
          const gp_Circ circ = c.Circle();
          const Vec3 d = ToVec(circ.Axis().Direction());
          if (LineDistance(fi.axis_point, ToVec(circ.Location()), d) <= tol.length) {
            fi.axis_direction = d;
            break;
          }
        }
        fi.revolution_surface = has_axis = true;
        break;
      }
      case GeomAbs_SurfaceOfExtrusion: {
        fi.extrusion_surface = true;
        fi.extrusion_direction = ToVec(s.Direction());
        AddDirection(fi.extrusion_direction, &fi.prism_directions, tol);
        break;
      }
      case GeomAbs_Plane: {
        const Vec3 normal = ToVec(s.Plane().Axis().Direction());
        for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More(); ex.Next()) {
          const TopoDS_Edge& edge = TopoDS::Edge(ex.Current());
          if (BRep_Tool::Degenerated(edge)) continue;
          const BRepAdaptor_Curve c(edge);
          if (c.GetType() == GeomAbs_Line) {
            AddDirection(ToVec(c.Line().Direction()), &fi.prism_directions, tol);
          } else if (c.GetType() == GeomAbs_Circle && !has_axis) {
            const gp_Circ circ = c.Circle();
            if (Parallel(ToVec(circ.Axis().Direction()), normal, tol)) {
              fi.axis_point = ToVec(circ.Location());
              fi.axis_direction = normal;
              has_axis = true;
            }
          }
        }
        break;
      }
      default:
        break;
    }
    // Prism directions: keep those the whole boundary agrees with.
    std::vector<Vec3> prism;
    for (const Vec3& d : fi.prism_directions)
      if (PrismAlong(face, d, tol)) prism.push_back(d);
    fi.prism_directions = std::move(prism);
    if (!has_axis) continue;
    bool invariant = true;
    for (TopExp_Explorer ex(face, TopAbs_EDGE); ex.More() && invariant; ex.Next()) {
      const TopoDS_Edge& edge = TopoDS::Edge(ex.Current());
      switch (EdgeAgainstAxis(edge, face, fi.axis_point, fi.axis_direction, tol)) {
        case EdgeKind::kInvariant: break;
        case EdgeKind::kOther: invariant = false; break;
        case EdgeKind::kMeridian: {
          const int e = edge_faces.FindIndex(edge);
          if (e == 0) {
            across[i].push_back(-1);
            break;
          }
          bool found = false;
          for (TopTools_ListOfShape::Iterator it(edge_faces(e)); it.More(); it.Next()) {
            const int other = face_map.FindIndex(it.Value()) - 1;
            if (other != i && other >= 0) {
              across[i].push_back(other);
              found = true;
            }
          }
          if (!found) across[i].push_back(-1);
          break;
        }
      }
    }
    candidate[i] = invariant ? 1 : 0;
  }
  // A face with meridian edges is invariant together with the faces across
  // them: those must be candidates about the same axis (iterated until no
  // face is dropped).
  auto coaxial = [&](const FaceInfo& a, const FaceInfo& b) {
    return Parallel(a.axis_direction, b.axis_direction, tol) &&
           LineDistance(b.axis_point, a.axis_point, a.axis_direction) <= tol.length;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (int i = 0; i < n; ++i) {
      if (!candidate[i]) continue;
      for (int32_t j : across[i]) {
        if (j >= 0 && candidate[j] && coaxial(info->faces[i], info->faces[j])) continue;
        candidate[i] = 0;
        changed = true;
        break;
      }
    }
  }
  for (int i = 0; i < n; ++i) info->faces[i].revolution_face = candidate[i] != 0;
}
// Marks the faces of closed, consistently oriented shells (OpenCASCADE's
// own shell checks: every edge shared by two faces of the shell, used in
// opposite directions), and turns a shell that encloses a negative volume
// outward by flipping its faces' `reversed`. Faces of other shells, and
// faces in no shell, stay unoriented.
void MarkOrientedShells(const TopoDS_Shape& shape, const TopTools_IndexedMapOfShape& face_map,
                        ModelInfo* info) {
  for (TopExp_Explorer ex(shape, TopAbs_SHELL); ex.More(); ex.Next()) {
    const TopoDS_Shell& shell = TopoDS::Shell(ex.Current());
    BRepCheck_Shell check(shell);
    if (check.Closed() != BRepCheck_NoError || check.Orientation() != BRepCheck_NoError) continue;
    GProp_GProps props;
    BRepGProp::VolumeProperties(shell, props);
    const bool inside_out = props.Mass() < 0;
    for (TopExp_Explorer fx(shell, TopAbs_FACE); fx.More(); fx.Next()) {
      const int index = face_map.FindIndex(fx.Current());
      if (index <= 0) continue;
      FaceInfo& fi = info->faces[index - 1];
      // The first shell a face is met in decides (a face shared by two
      // shells is an internal wall: rare, and either is outward for one).
      if (fi.oriented) continue;
      fi.oriented = true;
      // face_map holds the orientation of the face's first occurrence; flip
      // only when that is the occurrence in this shell.
      if (inside_out && fx.Current().Orientation() == face_map(index).Orientation())
        fi.reversed = !fi.reversed;
    }
  }
}

}  // namespace

BrepModel::BrepModel(std::shared_ptr<const Data> data) : data_(std::move(data)) {}

const ModelInfo& BrepModel::info() const { return data_->info; }
const TopoDS_Shape& BrepModel::shape() const { return data_->shape; }
const TopoDS_Face& BrepModel::face(int index) const { return data_->faces[index]; }
int BrepModel::face_count() const { return static_cast<int>(data_->faces.size()); }

absl::StatusOr<BrepModel> BrepModel::FromShape(const TopoDS_Shape& shape,
                                               const std::string& name) {
  QuietOcct();
  auto data = std::make_shared<Data>();
  data->shape = shape;
  ModelInfo& info = data->info;
  info.path = name;
  info.source_unit = "mm";
  try {
    OCC_CATCH_SIGNALS
    TopTools_IndexedMapOfShape face_map;
    TopExp::MapShapes(shape, TopAbs_FACE, face_map);
    if (face_map.Extent() == 0) return Error(name, "the model contains no faces");
    Vec3 weighted = Vec3::Zero();
    for (int i = 1; i <= face_map.Extent(); ++i) {
      const TopoDS_Face& face = TopoDS::Face(face_map(i));
      data->faces.push_back(face);
      FaceInfo fi;
      fi.index = i - 1;
      fi.reversed = face.Orientation() == TopAbs_REVERSED;
      fi.surface = ToSurfaceType(BRepAdaptor_Surface(face, Standard_False).GetType());
      GProp_GProps props;
      BRepGProp::SurfaceProperties(face, props);
      fi.area = std::abs(props.Mass());
      const gp_Pnt c = props.CentreOfMass();
      weighted += fi.area * Vec3(c.X(), c.Y(), c.Z());
      Bnd_Box box;
      BRepBndLib::AddOptimal(face, box, Standard_False, Standard_False);
      fi.bbox = ToBox(box);
      info.bbox.Add(fi.bbox);
      info.area += fi.area;
      info.faces.push_back(fi);
    }
    MarkOrientedShells(shape, face_map, &info);
    info.diagonal = info.bbox.Diagonal();
    info.centroid = info.area > 0 ? Vec3(weighted / info.area) : info.bbox.Center();

    TopTools_IndexedDataMapOfShapeListOfShape edge_faces;
    TopExp::MapShapesAndUniqueAncestors(shape, TopAbs_EDGE, TopAbs_FACE, edge_faces);
    std::set<std::pair<int32_t, int32_t>> adjacency;
    for (int e = 1; e <= edge_faces.Extent(); ++e) {
      std::vector<int32_t> ids;
      for (TopTools_ListOfShape::Iterator it(edge_faces(e)); it.More(); it.Next()) {
        const int id = face_map.FindIndex(it.Value()) - 1;
        if (id >= 0) ids.push_back(id);
      }
      for (size_t a = 0; a < ids.size(); ++a)
        for (size_t b = a + 1; b < ids.size(); ++b)
          if (ids[a] != ids[b])
            adjacency.insert({std::min(ids[a], ids[b]), std::max(ids[a], ids[b])});
    }
    info.adjacency.assign(adjacency.begin(), adjacency.end());
    AnalyseInvariance(face_map, edge_faces, &info);
  } catch (const Standard_Failure& e) {
    return Error(name, absl::StrCat("OpenCASCADE failed while analysing the model: ",
                                    e.GetMessageString()));
  }
  if (!(info.diagonal > 0.0))
    return Error(name, "the model has an empty or degenerate bounding box");
  return BrepModel(std::move(data));
}

absl::StatusOr<BrepModel> BrepModel::Read(const std::string& path) {
  QuietOcct();
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) return absl::NotFoundError(absl::StrCat(path, ": no such file"));
  if (fs::is_directory(st)) return Error(path, "is a directory, not a model file");
  if (!fs::is_regular_file(st)) return Error(path, "is not a regular file");
  const uintmax_t size = fs::file_size(path, ec);
  if (ec) return Error(path, "cannot read the file size");
  if (size == 0) return Error(path, "the file is empty");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error(path, "cannot open the file for reading (permission denied?)");
  std::string head(512, '\0');
  in.read(head.data(), head.size());
  head.resize(static_cast<size_t>(in.gcount()));
  if (head.empty()) return Error(path, "cannot read the file");

  const std::optional<ModelFormat> by_ext = FormatFromExtension(path);
  const std::optional<ModelFormat> by_content = FormatFromContent(head);
  if (!by_content) {
    if (by_ext)
      return Error(path, absl::StrCat("the content is not ", std::string(ModelFormatName(*by_ext)),
                                      " (unrecognised header)"));
    return Error(path, "unknown format: neither the extension nor the content is "
                       "STEP, IGES or BREP");
  }
  if (by_ext && *by_ext != *by_content)
    return Error(path, absl::StrCat("the extension says ", std::string(ModelFormatName(*by_ext)),
                                    " but the content is ", std::string(ModelFormatName(*by_content))));
  const ModelFormat format = *by_content;

  // Truncation checks the readers do not all make.
  const std::string last = LastNonBlankLine(path);
  if (format == ModelFormat::kStep && last.find("END-ISO-10303-21") == std::string::npos)
    return Error(path, "truncated STEP file (no END-ISO-10303-21 terminator)");
  if (format == ModelFormat::kIges && (last.size() < 73 || last[72] != 'T'))
    return Error(path, "truncated IGES file (no terminate section)");

  std::string unit = "mm";
  absl::StatusOr<TopoDS_Shape> shape = absl::InternalError("unread");
  try {
    OCC_CATCH_SIGNALS
    switch (format) {
      case ModelFormat::kStep: shape = ReadStep(path, &unit); break;
      case ModelFormat::kIges: shape = ReadIges(path, &unit); break;
      case ModelFormat::kBrep: shape = ReadBrep(path); break;
    }
  } catch (const Standard_Failure& e) {
    return Error(path, absl::StrCat("OpenCASCADE failed while reading: ",
                                    e.GetMessageString()));
  } catch (const std::exception& e) {
    return Error(path, absl::StrCat("failed while reading: ", e.what()));
  }
  if (!shape.ok()) return shape.status();
  if (shape->IsNull()) return Error(path, "the file holds no shape");
  absl::StatusOr<BrepModel> model = FromShape(*shape, path);
  if (!model.ok()) return model.status();
  if (model->info().adjacency.empty() && model->face_count() > 1) {
    // IGES (and some STEP) files store faces without shared edges. Sew
    // them so that adjacency, and with it cross-face validation, exists;
    // the sewn shape is the model from here on (its face order defines the
    // face numbering).
    try {
      OCC_CATCH_SIGNALS
      const double diagonal = model->info().diagonal;
      BRepBuilderAPI_Sewing sewing(diagonal > 0 ? 1e-4 * diagonal : 1e-6);
      sewing.Add(*shape);
      sewing.Perform();
      const TopoDS_Shape sewn = sewing.SewedShape();
      if (!sewn.IsNull()) {
        absl::StatusOr<BrepModel> sewn_model = FromShape(sewn, path);
        if (sewn_model.ok() && sewn_model->face_count() == model->face_count())
          model = std::move(sewn_model);
      }
    } catch (const Standard_Failure&) {
      // Keep the unsewn model: it only lacks cross-face links.
    }
  }
  auto data = std::make_shared<Data>(*model->data_);
  data->info.format = format;
  data->info.source_unit = unit;
  data->info.unit_to_mm = format == ModelFormat::kBrep ? 1.0 : UnitToMm(unit);
  return BrepModel(std::move(data));
}

}  // namespace isodex
