#include "indexer/record_wire.h"

#include <cstring>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "storage/record_checks.h"
#include "storage/record_codec.h"

namespace isodex {
namespace {

class Writer {
 public:
  template <typename T>
  void Raw(T v) {
    static_assert(std::is_arithmetic_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void Count(size_t n) { Raw<uint64_t>(n); }
  void Bytes(std::string_view s) {
    Count(s.size());
    out_.append(s.data(), s.size());
  }
  void Vec(const Vec3& v) {
    for (int i = 0; i < 3; ++i) Raw<double>(v[i]);
  }
  void Box(const Box3& b) {
    Vec(b.min);
    Vec(b.max);
  }
  void Ints(const std::vector<int32_t>& v) {
    Count(v.size());
    for (int32_t x : v) Raw(x);
  }
  void Floats(const std::vector<float>& v) {
    Count(v.size());
    for (float x : v) Raw(x);
  }
  void Params(const IsometryParams& p) {
    Raw<int32_t>(static_cast<int32_t>(p.cls));
    Vec(p.axis_point);
    Vec(p.axis_direction);
    Raw(p.angle);
    Vec(p.plane_point);
    Vec(p.plane_normal);
    Vec(p.translation);
  }
  void PatchOf(const Patch& p) {
    Ints(p.faces);
    Raw(p.area);
    Raw(p.points);
  }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(std::string_view bytes) : in_(bytes) {}

  template <typename T>
  bool Raw(T* v) {
    if (in_.size() < sizeof(T)) return Fail();
    std::memcpy(v, in_.data(), sizeof(T));
    in_.remove_prefix(sizeof(T));
    return true;
  }
  // A count of elements of at least `min_bytes` each: bounded by the bytes
  // left, so a damaged count cannot allocate without limit.
  bool Count(size_t* n, size_t min_bytes) {
    uint64_t v = 0;
    if (!Raw(&v)) return false;
    if (min_bytes > 0 && v > in_.size() / min_bytes) return Fail();
    *n = static_cast<size_t>(v);
    return true;
  }
  bool Bytes(std::string* s) {
    size_t n = 0;
    if (!Count(&n, 1)) return false;
    s->assign(in_.data(), n);
    in_.remove_prefix(n);
    return true;
  }
  bool Vec(Vec3* v) { return Raw(&v->x()) && Raw(&v->y()) && Raw(&v->z()); }
  bool Box(Box3* b) { return Vec(&b->min) && Vec(&b->max); }
  bool Ints(std::vector<int32_t>* v) {
    size_t n = 0;
    if (!Count(&n, sizeof(int32_t))) return false;
    v->resize(n);
    for (int32_t& x : *v)
      if (!Raw(&x)) return false;
    return true;
  }
  bool Floats(std::vector<float>* v) {
    size_t n = 0;
    if (!Count(&n, sizeof(float))) return false;
    v->resize(n);
    for (float& x : *v)
      if (!Raw(&x)) return false;
    return true;
  }
  template <typename E>
  bool Enum(E* e, int32_t count) {
    int32_t v = 0;
    if (!Raw(&v)) return false;
    if (v < 0 || v >= count) return Fail();
    *e = static_cast<E>(v);
    return true;
  }
  bool Params(IsometryParams* p) {
    return Enum(&p->cls, kIsometryClassCount) && Vec(&p->axis_point) &&
           Vec(&p->axis_direction) && Raw(&p->angle) && Vec(&p->plane_point) &&
           Vec(&p->plane_normal) && Vec(&p->translation);
  }
  bool PatchOf(Patch* p) { return Ints(&p->faces) && Raw(&p->area) && Raw(&p->points); }
  bool Bool(bool* b) {
    uint8_t v = 0;
    if (!Raw(&v) || v > 1) return Fail();
    *b = v == 1;
    return true;
  }
  bool done() const { return in_.empty(); }
  bool failed() const { return failed_; }

 private:
  bool Fail() {
    failed_ = true;
    return false;
  }
  std::string_view in_;
  bool failed_ = false;
};

constexpr int32_t kGroupTypeCount = 6;
constexpr int32_t kPartStatusCount = 2;
constexpr int32_t kModelFormatCount = 3;

void WriteModel(Writer& w, const ModelInfo& m) {
  w.Bytes(m.path);
  w.Raw<int32_t>(static_cast<int32_t>(m.format));
  w.Bytes(m.source_unit);
  w.Raw(m.unit_to_mm);
  w.Count(m.faces.size());
  for (const FaceInfo& f : m.faces) {
    w.Raw(f.index);
    w.Raw<int32_t>(static_cast<int32_t>(f.surface));
    w.Raw<uint8_t>(f.reversed);
    w.Raw(f.area);
    w.Box(f.bbox);
  }
  w.Count(m.adjacency.size());
  for (const auto& [a, b] : m.adjacency) {
    w.Raw(a);
    w.Raw(b);
  }
  w.Box(m.bbox);
  w.Raw(m.diagonal);
  w.Raw(m.area);
  w.Vec(m.centroid);
}

bool ReadModel(Reader& r, ModelInfo* m) {
  size_t n = 0;
  if (!r.Bytes(&m->path) || !r.Enum(&m->format, kModelFormatCount) || !r.Bytes(&m->source_unit) ||
      !r.Raw(&m->unit_to_mm) || !r.Count(&n, 4 + 4 + 1 + 8 + 48))
    return false;
  m->faces.resize(n);
  for (FaceInfo& f : m->faces)
    if (!r.Raw(&f.index) || !r.Enum(&f.surface, kSurfaceTypeCount) || !r.Bool(&f.reversed) ||
        !r.Raw(&f.area) || !r.Box(&f.bbox))
      return false;
  if (!r.Count(&n, 8)) return false;
  m->adjacency.resize(n);
  for (auto& [a, b] : m->adjacency)
    if (!r.Raw(&a) || !r.Raw(&b)) return false;
  return r.Box(&m->bbox) && r.Raw(&m->diagonal) && r.Raw(&m->area) && r.Vec(&m->centroid);
}

void WriteDetection(Writer& w, const Detection& d) {
  w.Count(d.classes.size());
  for (const ClassClusters& c : d.classes) {
    w.Raw<int32_t>(static_cast<int32_t>(c.cls));
    w.Raw(c.votes);
    w.Raw(c.noise);
    w.Count(c.clusters.size());
    for (const ClusterSummary& s : c.clusters) {
      w.Params(s.representative);
      w.Raw(s.size);
      w.Raw(s.spread);
      w.Raw(s.symmetry);
    }
  }
  w.Count(d.symmetries.size());
  for (const Symmetry& s : d.symmetries) {
    w.Raw(s.id);
    w.Params(s.params);
    for (int i = 0; i < 9; ++i) w.Raw<double>(s.transform.rotation(i / 3, i % 3));
    w.Vec(s.transform.translation);
    w.PatchOf(s.patch_a);
    w.PatchOf(s.patch_b);
    w.Raw(s.support);
    w.Raw(s.rms_deviation);
    w.Raw(s.coverage);
  }
  w.Count(d.groups.size());
  for (const SymmetryGroup& g : d.groups) {
    w.Raw<int32_t>(static_cast<int32_t>(g.type));
    w.Raw(g.order);
    w.Ints(g.members);
    w.Vec(g.axis_point);
    w.Vec(g.axis_direction);
    w.Vec(g.step);
    w.Ints(g.faces);
    w.Raw(g.coverage);
  }
  const StageTimings& t = d.timings;
  for (double v : {t.read_ms, t.sample_ms, t.pair_ms, t.cluster_ms, t.validate_ms, t.total_ms})
    w.Raw(v);
  w.Raw(d.net_points);
  w.Raw(d.pairing_points);
  w.Raw(d.spacing);
  w.Raw(d.seed);
  w.Raw<uint8_t>(d.validation_truncated);
}

bool ReadDetection(Reader& r, Detection* d) {
  size_t n = 0;
  if (!r.Count(&n, 20)) return false;
  d->classes.resize(n);
  for (ClassClusters& c : d->classes) {
    size_t k = 0;
    if (!r.Enum(&c.cls, kIsometryClassCount) || !r.Raw(&c.votes) || !r.Raw(&c.noise) ||
        !r.Count(&k, 140))
      return false;
    c.clusters.resize(k);
    for (ClusterSummary& s : c.clusters)
      if (!r.Params(&s.representative) || !r.Raw(&s.size) || !r.Raw(&s.spread) ||
          !r.Raw(&s.symmetry))
        return false;
  }
  if (!r.Count(&n, 100)) return false;
  d->symmetries.resize(n);
  for (Symmetry& s : d->symmetries) {
    if (!r.Raw(&s.id) || !r.Params(&s.params)) return false;
    for (int i = 0; i < 9; ++i)
      if (!r.Raw(&s.transform.rotation(i / 3, i % 3))) return false;
    if (!r.Vec(&s.transform.translation) || !r.PatchOf(&s.patch_a) || !r.PatchOf(&s.patch_b) ||
        !r.Raw(&s.support) || !r.Raw(&s.rms_deviation) || !r.Raw(&s.coverage))
      return false;
  }
  if (!r.Count(&n, 88)) return false;
  d->groups.resize(n);
  for (SymmetryGroup& g : d->groups)
    if (!r.Enum(&g.type, kGroupTypeCount) || !r.Raw(&g.order) || !r.Ints(&g.members) ||
        !r.Vec(&g.axis_point) || !r.Vec(&g.axis_direction) || !r.Vec(&g.step) ||
        !r.Ints(&g.faces) || !r.Raw(&g.coverage))
      return false;
  StageTimings& t = d->timings;
  for (double* v : {&t.read_ms, &t.sample_ms, &t.pair_ms, &t.cluster_ms, &t.validate_ms,
                    &t.total_ms})
    if (!r.Raw(v)) return false;
  return r.Raw(&d->net_points) && r.Raw(&d->pairing_points) && r.Raw(&d->spacing) &&
         r.Raw(&d->seed) && r.Bool(&d->validation_truncated);
}

}  // namespace

std::string EncodeRecordWire(const PartRecord& record) {
  Writer w;
  w.Bytes(record.part_id);
  w.Bytes(record.source_path);
  w.Bytes(record.sha256);
  w.Bytes(record.detector_version);
  w.Raw<int32_t>(static_cast<int32_t>(record.status));
  w.Bytes(record.error);
  w.Raw(record.indexed_at_unix);
  WriteModel(w, record.model);
  WriteDetection(w, record.detection);
  w.Count(record.signatures.size());
  for (const FaceSignatures& f : record.signatures) {
    w.Raw(f.face);
    w.Bytes(EncodeSignatures(f.points));
  }
  w.Raw(record.signature_spacing);
  w.Floats(record.descriptors.global);
  w.Count(record.descriptors.per_face.size());
  for (const std::vector<float>& d : record.descriptors.per_face) w.Floats(d);
  return w.Take();
}

absl::StatusOr<PartRecord> DecodeRecordWire(std::string_view bytes) {
  Reader r(bytes);
  PartRecord record;
  size_t n = 0;
  bool ok = r.Bytes(&record.part_id) && r.Bytes(&record.source_path) && r.Bytes(&record.sha256) &&
            r.Bytes(&record.detector_version) && r.Enum(&record.status, kPartStatusCount) &&
            r.Bytes(&record.error) && r.Raw(&record.indexed_at_unix) &&
            ReadModel(r, &record.model) && ReadDetection(r, &record.detection) &&
            r.Count(&n, 12);
  if (ok) {
    record.signatures.resize(n);
    for (FaceSignatures& f : record.signatures) {
      std::string blob;
      if (!r.Raw(&f.face) || !r.Bytes(&blob)) {
        ok = false;
        break;
      }
      absl::StatusOr<std::vector<StoredSignature>> points = DecodeSignatures(blob);
      if (!points.ok())
        return absl::DataLossError(absl::StrCat("worker message: face ", f.face, " signatures: ",
                                                points.status().message()));
      f.points = *std::move(points);
    }
  }
  ok = ok && r.Raw(&record.signature_spacing) && r.Floats(&record.descriptors.global) &&
       r.Count(&n, 8);
  if (ok) {
    record.descriptors.per_face.resize(n);
    for (std::vector<float>& d : record.descriptors.per_face)
      if (!r.Floats(&d)) {
        ok = false;
        break;
      }
  }
  if (!ok) return absl::DataLossError("worker message truncated or damaged");
  if (!r.done()) return absl::DataLossError("worker message has trailing bytes");
  // A worker that read a hostile file may itself be subverted: what it
  // sends is range-checked as a stored record is.
  const absl::Status ranges = CheckRecordRanges(record);
  if (!ranges.ok())
    return absl::DataLossError(absl::StrCat("worker message: ", ranges.message()));
  return record;
}

std::string EncodeMeshWire(const ModelMesh& mesh) {
  Writer w;
  w.Raw(mesh.empty_faces);
  w.Count(mesh.faces.size());
  for (const FaceMesh& f : mesh.faces) {
    w.Raw(f.face);
    for (const auto* points : {&f.positions, &f.normals}) {
      w.Count(points->size());
      for (const Eigen::Vector3f& p : *points)
        for (int i = 0; i < 3; ++i) w.Raw(p[i]);
    }
    w.Count(f.triangles.size());
    for (const auto& t : f.triangles)
      for (uint32_t v : t) w.Raw(v);
  }
  return w.Take();
}

namespace {

bool ReadFaceMesh(Reader& r, FaceMesh* f) {
  size_t n = 0;
  if (!r.Raw(&f->face)) return false;
  for (auto* points : {&f->positions, &f->normals}) {
    if (!r.Count(&n, 12)) return false;
    points->resize(n);
    for (Eigen::Vector3f& p : *points)
      if (!r.Raw(&p[0]) || !r.Raw(&p[1]) || !r.Raw(&p[2])) return false;
  }
  if (!r.Count(&n, 12)) return false;
  f->triangles.resize(n);
  for (auto& t : f->triangles)
    for (uint32_t& v : t)
      if (!r.Raw(&v)) return false;
  return true;
}

}  // namespace

absl::StatusOr<ModelMesh> DecodeMeshWire(std::string_view bytes, int64_t face_count) {
  Reader r(bytes);
  ModelMesh mesh;
  size_t n = 0;
  bool ok = r.Raw(&mesh.empty_faces) && r.Count(&n, 4 + 3 * 8);
  if (ok) {
    mesh.faces.resize(n);
    for (FaceMesh& f : mesh.faces)
      if (!ReadFaceMesh(r, &f)) {
        ok = false;
        break;
      }
  }
  if (!ok) return absl::DataLossError("worker mesh truncated or damaged");
  if (!r.done()) return absl::DataLossError("worker mesh has trailing bytes");
  if (static_cast<int64_t>(mesh.faces.size()) != face_count)
    return absl::DataLossError(absl::StrCat("worker mesh has ", mesh.faces.size(),
                                            " faces, the model ", face_count));
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const FaceMesh& f = mesh.faces[i];
    if (f.face != static_cast<int64_t>(i))
      return absl::DataLossError(absl::StrCat("worker mesh: face ", i, " says it is face ", f.face));
    if (f.normals.size() != f.positions.size())
      return absl::DataLossError(absl::StrCat("worker mesh: face ", f.face, " has ",
                                              f.normals.size(), " normals for ",
                                              f.positions.size(), " vertices"));
    for (const auto& t : f.triangles)
      for (uint32_t v : t)
        if (v >= f.positions.size())
          return absl::DataLossError(absl::StrCat("worker mesh: face ", f.face,
                                                  " has a triangle on vertex ", v, " of ",
                                                  f.positions.size()));
  }
  return mesh;
}

}  // namespace isodex
