// Deterministic PartRecords for the storage tests and benchmark: every
// field set to a non-default value drawn from a seeded generator.
#ifndef ISODEX_TESTS_UTIL_STORAGE_FIXTURES_H_
#define ISODEX_TESTS_UTIL_STORAGE_FIXTURES_H_

#include <cstdint>
#include <random>
#include <string>

#include "storage/part_record.h"
#include "storage/record_codec.h"

namespace isodex::testing {

struct RecordShape {
  int32_t faces = 6;
  int32_t points_per_face = 20;
  int32_t symmetries = 3;
  int32_t global_dims = 8;  // 0: no global descriptor
  int32_t face_dims = 4;    // 0: no face descriptors
};

inline RecordShape Shape(int32_t faces, int32_t points_per_face,
                         int32_t symmetries, int32_t global_dims = 8,
                         int32_t face_dims = 4) {
  RecordShape s;
  s.faces = faces;
  s.points_per_face = points_per_face;
  s.symmetries = symmetries;
  s.global_dims = global_dims;
  s.face_dims = face_dims;
  return s;
}

inline PartRecord MakeRecord(const std::string& part_id, uint64_t seed,
                             const RecordShape& shape = {}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  auto vec = [&] { return Vec3(u(rng), u(rng), u(rng)); };
  auto box = [&] {
    Box3 b;
    b.Add(vec());
    b.Add(vec());
    return b;
  };
  auto params = [&](int cls) {
    IsometryParams p;
    p.cls = static_cast<IsometryClass>(cls % kIsometryClassCount);
    p.axis_point = vec();
    p.axis_direction = vec().normalized();
    p.angle = std::abs(u(rng)) / 40.0;
    p.plane_point = vec();
    p.plane_normal = vec().normalized();
    p.translation = vec();
    return p;
  };

  PartRecord r;
  r.part_id = part_id;
  r.source_path = "/data/parts/" + part_id + ".step";
  r.sha256 = "sha-" + std::to_string(seed % 7);
  r.detector_version = "isodex-detect-0.1";
  r.status = PartStatus::kIndexed;
  r.indexed_at_unix = 1700000000 + static_cast<int64_t>(seed);
  ModelInfo& m = r.model;
  m.path = r.source_path + "#model";
  m.format = static_cast<ModelFormat>(seed % 3);
  m.source_unit = "inch";
  m.unit_to_mm = 25.4;
  for (int32_t f = 0; f < shape.faces; ++f) {
    FaceInfo fi;
    fi.index = f;
    fi.surface = static_cast<SurfaceType>((f + seed) % kSurfaceTypeCount);
    fi.reversed = (f % 2) == 1;
    fi.area = std::abs(u(rng)) + 1.0;
    fi.bbox = box();
    m.faces.push_back(fi);
    if (f > 0) m.adjacency.push_back({f - 1, f});
  }
  m.bbox = box();
  m.diagonal = m.bbox.Diagonal();
  m.area = std::abs(u(rng)) * 10.0;
  m.centroid = vec();

  Detection& d = r.detection;
  for (int c = 0; c < 2; ++c) {
    ClassClusters cc;
    cc.cls = static_cast<IsometryClass>(2 + 2 * c);
    cc.votes = 100 + c;
    cc.noise = 7 + c;
    for (int k = 0; k < 2 + c; ++k) {
      ClusterSummary s;
      s.representative = params(2 + 2 * c);
      s.size = 10 * (k + 1);
      s.spread = std::abs(u(rng)) / 1000.0;
      s.symmetry = k == 0 && c < shape.symmetries ? c : -1;
      cc.clusters.push_back(s);
    }
    d.classes.push_back(cc);
  }
  for (int32_t s = 0; s < shape.symmetries; ++s) {
    Symmetry y;
    y.id = s;
    y.params = params(s + 1);
    y.transform.rotation = RigidTransform::Rotation(vec(), 0.1 * (s + 1)).rotation;
    y.transform.translation = vec();
    for (int32_t f = 0; f < shape.faces; f += 2) y.patch_a.faces.push_back(f);
    for (int32_t f = 1; f < shape.faces; f += 3) y.patch_b.faces.push_back(f);
    y.patch_a.area = std::abs(u(rng));
    y.patch_b.area = std::abs(u(rng));
    y.patch_a.points = 100 + s;
    y.patch_b.points = 90 + s;
    y.support = 50 + s;
    y.rms_deviation = std::abs(u(rng)) / 1e4;
    y.coverage = std::abs(u(rng)) / 100.0;
    d.symmetries.push_back(y);
  }
  SymmetryGroup g;
  g.type = GroupType::kCyclic;
  g.order = 4;
  for (int32_t s = 0; s < shape.symmetries; ++s) g.members.push_back(s);
  g.axis_point = vec();
  g.axis_direction = vec().normalized();
  g.step = vec();
  d.groups.push_back(g);
  SymmetryGroup mirror;
  mirror.type = GroupType::kMirror;
  if (shape.symmetries > 0) mirror.members = {0};
  mirror.coverage = 0.5;
  d.groups.push_back(mirror);
  SymmetryGroup revolution;  // a continuous group found from faces
  revolution.type = GroupType::kRevolution;
  revolution.order = 0;
  revolution.axis_point = vec();
  revolution.axis_direction = vec().normalized();
  for (int32_t f = 0; f < shape.faces; f += 2) revolution.faces.push_back(f);
  revolution.coverage = std::abs(u(rng)) / 2.0;
  d.groups.push_back(revolution);
  d.timings = {1.5, 2.5, 3.5, 4.5, 5.5, 17.5};
  d.net_points = shape.faces * shape.points_per_face;
  d.pairing_points = d.net_points / 2;
  d.spacing = 0.75;
  d.seed = 0xF00DF00DF00DF00Dull + seed;  // above 2^63: tests the bit cast

  std::uniform_real_distribution<float> kd(-0.5f, 0.5f);
  for (int32_t f = 0; f < shape.faces; ++f) {
    if (f == 1) continue;  // a face without stored signatures
    FaceSignatures fs;
    fs.face = f;
    for (int32_t p = 0; p < shape.points_per_face; ++p) {
      StoredSignature s;
      s.position = vec().cast<float>();
      s.normal = vec().normalized().cast<float>();
      s.t1 = s.normal.unitOrthogonal();
      const float a = kd(rng), b = kd(rng);
      s.k1 = std::max(a, b);
      s.k2 = std::min(a, b);
      s.umbilic = (p % 10) == 3;
      fs.points.push_back(s);
    }
    r.signatures.push_back(fs);
  }
  // As the store keeps them (layout 2), so that Get returns them exactly.
  r.signatures = QuantisedSignatures(r.signatures);
  r.signature_spacing = 2.25;
  std::uniform_real_distribution<float> dd(0.0f, 1.0f);
  for (int32_t i = 0; i < shape.global_dims; ++i)
    r.descriptors.global.push_back(dd(rng));
  if (shape.face_dims > 0) {
    for (int32_t f = 0; f < shape.faces; ++f) {
      std::vector<float> v;
      for (int32_t i = 0; i < shape.face_dims; ++i) v.push_back(dd(rng));
      r.descriptors.per_face.push_back(v);
    }
  }
  // As the face table and detection blobs keep them (f32 areas, boxes and
  // detection reals).
  QuantiseFaceTable(&r);
  QuantiseDetection(&r.detection);
  return r;
}

}  // namespace isodex::testing

#endif  // ISODEX_TESTS_UTIL_STORAGE_FIXTURES_H_
