#include "storage/record_checks.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// The enums' sizes (persistent values 0 .. count - 1).
constexpr int kModelFormatCount = 3;
constexpr int kGroupTypeCount = 6;

// Collects the first problem; later checks are skipped once one is found.
class Checker {
 public:
  explicit Checker(const PartRecord& r) : part_(r.part_id) {}

  // True when `ok`; else records `what` (evaluated only then).
  template <typename What>
  bool Expect(bool ok, What&& what) {
    if (!ok && problem_.empty()) problem_ = what();
    return ok && problem_.empty();
  }
  bool InRange(int64_t v, int64_t end, const char* what) {
    return Expect(v >= 0 && v < end,
                  [&] { return absl::StrCat(what, " ", v, " out of range [0, ", end, ")"); });
  }
  bool NonNegative(int64_t v, const char* what) {
    return Expect(v >= 0, [&] { return absl::StrCat(what, " ", v, " is negative"); });
  }
  bool Finite(double v, const char* what) {
    return Expect(std::isfinite(v), [&] { return absl::StrCat(what, " ", v, " is not finite"); });
  }
  template <typename V>
  bool FiniteAll(const V& v, const char* what) {
    for (int64_t i = 0; i < static_cast<int64_t>(v.size()); ++i)
      if (!Finite(v[i], what)) return false;
    return true;
  }
  bool Faces(const std::vector<int32_t>& faces, int64_t count, const char* what) {
    for (int32_t f : faces)
      if (!InRange(f, count, what)) return false;
    return true;
  }
  bool ok() const { return problem_.empty(); }

  absl::Status status() const {
    if (problem_.empty()) return absl::OkStatus();
    return absl::DataLossError(absl::StrCat("part '", part_, "': ", problem_));
  }

 private:
  const std::string& part_;
  std::string problem_;
};

void CheckModel(const ModelInfo& m, Checker& c) {
  c.InRange(static_cast<int>(m.format), kModelFormatCount, "model format");
  c.Expect(std::isfinite(m.unit_to_mm) && m.unit_to_mm > 0,
           [&] { return absl::StrCat("unit factor ", m.unit_to_mm, " is not a positive number"); });
  c.Expect(std::isfinite(m.area) && m.area >= 0,
           [&] { return absl::StrCat("model area ", m.area, " is not a number >= 0"); });
  const int64_t faces = static_cast<int64_t>(m.faces.size());
  for (int64_t i = 0; i < faces && c.ok(); ++i) {
    const FaceInfo& f = m.faces[i];
    c.Expect(f.index == i, [&] { return absl::StrCat("face ", i, " says it is face ", f.index); });
    c.InRange(static_cast<int>(f.surface), kSurfaceTypeCount, "surface type");
    c.Expect(std::isfinite(f.area) && f.area >= 0,
             [&] { return absl::StrCat("face ", i, " has area ", f.area); });
  }
  for (const std::pair<int32_t, int32_t>& pair : m.adjacency) {
    const int32_t a = pair.first, b = pair.second;
    if (!c.InRange(a, faces, "adjacent face") || !c.InRange(b, faces, "adjacent face")) break;
    if (!c.Expect(a != b, [&] { return absl::StrCat("face ", a, " adjacent to itself"); })) break;
  }
}

void CheckSignatures(const PartRecord& r, Checker& c) {
  c.Expect(std::isfinite(r.signature_spacing) && r.signature_spacing >= 0, [&] {
    return absl::StrCat("signature spacing ", r.signature_spacing, " is not a number >= 0");
  });
  const int64_t faces = static_cast<int64_t>(r.model.faces.size());
  int64_t previous = -1;
  for (const FaceSignatures& f : r.signatures) {
    if (!c.InRange(f.face, faces, "signatures of face") || !c.Expect(f.face > previous, [&] {
          return absl::StrCat("signatures of face ", f.face, " after face ", previous);
        }))
      return;
    previous = f.face;
    for (const StoredSignature& s : f.points)
      if (!c.FiniteAll(s.position, "signature position") ||
          !c.FiniteAll(s.normal, "signature normal") || !c.FiniteAll(s.t1, "signature tangent") ||
          !c.Finite(s.k1, "signature k1") || !c.Finite(s.k2, "signature k2"))
        return;
  }
}

void CheckDescriptors(const PartRecord& r, Checker& c) {
  const PartDescriptors& d = r.descriptors;
  c.FiniteAll(d.global, "global descriptor value");
  if (d.per_face.empty()) return;
  c.Expect(d.per_face.size() == r.model.faces.size(), [&] {
    return absl::StrCat(d.per_face.size(), " face descriptors for ", r.model.faces.size(),
                        " faces");
  });
  for (const std::vector<float>& v : d.per_face) {
    if (!c.Expect(!v.empty() && v.size() == d.per_face.front().size(),
                  [] { return std::string("face descriptors of unequal or zero size"); }) ||
        !c.FiniteAll(v, "face descriptor value"))
      return;
  }
}

void CheckClasses(const Detection& d, Checker& c) {
  const int64_t symmetries = static_cast<int64_t>(d.symmetries.size());
  for (const ClassClusters& cc : d.classes) {
    c.InRange(static_cast<int>(cc.cls), kIsometryClassCount, "isometry class");
    c.NonNegative(cc.votes, "class votes");
    c.NonNegative(cc.noise, "class noise");
    for (const ClusterSummary& s : cc.clusters) {
      c.InRange(static_cast<int>(s.representative.cls), kIsometryClassCount, "cluster class");
      c.NonNegative(s.size, "cluster size");
      c.Expect(s.symmetry >= -1 && s.symmetry < symmetries, [&] {
        return absl::StrCat("cluster validated into symmetry ", s.symmetry, " of ", symmetries);
      });
    }
  }
}

void CheckSymmetries(const Detection& d, int64_t faces, Checker& c) {
  for (size_t i = 0; i < d.symmetries.size() && c.ok(); ++i) {
    const Symmetry& s = d.symmetries[i];
    c.Expect(s.id == static_cast<int64_t>(i),
             [&] { return absl::StrCat("symmetry ", i, " has id ", s.id); });
    c.InRange(static_cast<int>(s.params.cls), kIsometryClassCount, "symmetry class");
    c.NonNegative(s.support, "symmetry support");
    c.NonNegative(s.patch_a.points, "patch points");
    c.NonNegative(s.patch_b.points, "patch points");
    c.Faces(s.patch_a.faces, faces, "patch face");
    c.Faces(s.patch_b.faces, faces, "patch face");
  }
  const int64_t symmetries = static_cast<int64_t>(d.symmetries.size());
  for (const SymmetryGroup& g : d.groups) {
    c.InRange(static_cast<int>(g.type), kGroupTypeCount, "group type");
    c.NonNegative(g.order, "group order");
    c.Faces(g.members, symmetries, "group member symmetry");
    c.Faces(g.faces, faces, "group face");
  }
  c.NonNegative(d.net_points, "net points");
  c.NonNegative(d.pairing_points, "pairing points");
  c.Expect(std::isfinite(d.spacing) && d.spacing >= 0,
           [&] { return absl::StrCat("net spacing ", d.spacing, " is not a number >= 0"); });
}

}  // namespace

absl::Status CheckRecordRanges(const PartRecord& record) {
  Checker c(record);
  CheckModel(record.model, c);
  CheckSignatures(record, c);
  CheckDescriptors(record, c);
  CheckClasses(record.detection, c);
  CheckSymmetries(record.detection, static_cast<int64_t>(record.model.faces.size()), c);
  return c.status();
}

}  // namespace isodex
