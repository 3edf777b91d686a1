// fuzz_seeds OUT_DIR: writes valid inputs of each fuzz target into
// OUT_DIR/<target>/, the corpus the fuzzers start from (made at run time,
// not committed): a record and a mesh on the worker wire, signature,
// float and adjacency blobs, an index file, and real BREP and STEP files
// of Debian's occt-misc when installed.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "indexer/record_wire.h"
#include "storage/record_codec.h"
#include "storage/vector_index.h"
#include "storage/vector_rows.h"

namespace {

namespace fs = std::filesystem;
using namespace isodex;

void Write(const fs::path& dir, const std::string& name, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary) << bytes;
}

PartRecord SmallRecord() {
  PartRecord r;
  r.part_id = "seed";
  r.model.faces.resize(3);
  for (int32_t f = 0; f < 3; ++f) {
    r.model.faces[f].index = f;
    r.model.faces[f].surface = static_cast<SurfaceType>(f);
    r.model.faces[f].area = 1.0 + f;
  }
  r.model.adjacency = {{0, 1}, {1, 2}};
  ClassClusters cc;
  cc.cls = IsometryClass::kReflection;
  cc.votes = 10;
  cc.clusters.push_back({});
  cc.clusters.back().symmetry = 0;
  r.detection.classes.push_back(cc);
  Symmetry s;
  s.patch_a.faces = {0};
  s.patch_b.faces = {2};
  r.detection.symmetries.push_back(s);
  SymmetryGroup g;
  g.members = {0};
  g.faces = {1};
  r.detection.groups.push_back(g);
  for (int32_t f : {0, 2}) {
    FaceSignatures fs_;
    fs_.face = f;
    fs_.points.resize(2);
    r.signatures.push_back(fs_);
  }
  r.descriptors.global = {0.5f, 0.25f};
  r.descriptors.per_face = {{1.0f}, {2.0f}, {3.0f}};
  return r;
}

ModelMesh SmallMesh() {
  ModelMesh m;
  for (int32_t f = 0; f < 3; ++f) {
    FaceMesh face;
    face.face = f;
    face.positions = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0), Eigen::Vector3f(0, 1, 0)};
    face.normals.assign(3, Eigen::Vector3f(0, 0, 1));
    face.triangles = {{0, 1, 2}};
    m.faces.push_back(face);
  }
  return m;
}

std::string IndexFile(const fs::path& dir) {
  VectorIndex index(3, 7);
  for (int64_t key : {1, 4}) {
    VectorChunk c;
    c.key = key;
    c.dims = 3;
    for (uint32_t r = 0; r < 3; ++r) {
      c.ids.push_back(MakeRowId(key, r));
      for (int d = 0; d < 3; ++d) c.values.push_back(0.1f * static_cast<float>(r + d));
    }
    (void)index.AddChunk(c);
  }
  const fs::path path = dir / "seed.idx";
  (void)index.Save(path.string());
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  fs::remove(path);
  return bytes.str();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const fs::path out = argv[1];
  fs::create_directories(out);
  Write(out / "record_wire_fuzz", "record", EncodeRecordWire(SmallRecord()));
  Write(out / "record_wire_fuzz", "mesh", std::string(1, '\3') + EncodeMeshWire(SmallMesh()));
  StoredSignature s;
  s.k1 = 0.5f;
  Write(out / "signature_blob_fuzz", "signatures", EncodeSignatures({s, s}));
  Write(out / "signature_blob_fuzz", "adjacency", EncodeAdjacency({{0, 1}, {2, 3}}));
  Write(out / "signature_blob_fuzz", "part_signatures",
        EncodePartSignatures({{0, {s, s}}, {2, {}}, {3, {s}}}));
  Write(out / "signature_blob_fuzz", "patch_faces", EncodePatchFaces({0, 1, 2, 7}, {3, 1}));
  {
    FaceTable t;
    for (int32_t i = 0; i < 3; ++i) {
      FaceInfo f;
      f.index = i;
      f.area = 1.5 * (i + 1);
      f.bbox.Add(Vec3(i, 0, 0));
      t.faces.push_back(f);
      t.signature_counts.push_back(i);
      t.descriptors.push_back({0.5f, 0.25f * i});
    }
    t.adjacency = {{0, 1}, {1, 2}};
    Write(out / "signature_blob_fuzz", "face_table", EncodeFaceTable(t).value());
    Detection d;
    d.classes.resize(1);
    d.classes[0].clusters.resize(2);
    d.symmetries.resize(1);
    d.symmetries[0].patch_a.faces = {0, 2};
    d.groups.resize(1);
    d.groups[0].members = {0};
    Write(out / "signature_blob_fuzz", "detection", EncodeDetectionBlob(d).value());
  }
  Write(out / "index_file_fuzz", "index", IndexFile(out));
  const struct {
    const char* file;
    char format;  // model_precheck_fuzz: even BREP, odd STEP
  } models[] = {{"occ/Room.brep", 0}, {"occ/mal_ecrou.brep", 0}, {"step/screw.step", 1}};
  for (const auto& m : models) {
    std::ifstream in(std::string("/usr/share/opencascade/data/") + m.file, std::ios::binary);
    if (!in) continue;
    std::ostringstream text;
    text << in.rdbuf();
    Write(out / "model_precheck_fuzz", fs::path(m.file).filename().string(),
          std::string(1, m.format) + text.str());
  }
  return 0;
}
