#include "eval/mechanical_score.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "absl/strings/numbers.h"
#include "absl/strings/string_view.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/part_symmetry.h"

namespace isodex::cli {
namespace {

std::string V(const Vec3& v) { return absl::StrFormat("(%.3g, %.3g, %.3g)", v.x(), v.y(), v.z()); }

struct Matcher {
  const Vec3& center;
  double diagonal;
  const MechanicalScoreOptions& o;

  // The line (p, d) is the true axis (q, e).
  bool SameLine(const Vec3& p, const Vec3& d, const Vec3& q, const Vec3& e) const {
    const double cos_tol = std::cos(o.angle_tolerance_deg * M_PI / 180.0);
    const Vec3 dn = d.normalized(), en = e.normalized();
    if (std::abs(dn.dot(en)) < cos_tol) return false;
    // Compare near the part: the true line's point nearest the centre
    // against the detected line, and the other way round.
    const Vec3 q0 = q + (center - q).dot(en) * en;
    const Vec3 p0 = p + (center - p).dot(dn) * dn;
    auto dist = [](const Vec3& x, const Vec3& a, const Vec3& u) {
      const Vec3 w = x - a;
      return (w - w.dot(u) * u).norm();
    };
    return dist(q0, p, dn) <= o.tolerance * diagonal && dist(p0, q, en) <= o.tolerance * diagonal;
  }

  // `angle` in [0, pi] is 360 k / n for some k coprime to n.
  bool GeneratesOrder(double angle, int n) const {
    const double k = angle * n / (2 * M_PI);
    const long kr = std::lround(k);
    if (kr < 1) return false;
    if (std::abs(k - kr) * 360.0 / n > o.angle_tolerance_deg) return false;
    return std::gcd(kr, static_cast<long>(n)) == 1;
  }
};

bool Whole(const Symmetry& s, const MechanicalScoreOptions& o) {
  PartSymmetryOptions po;
  po.min_coverage = o.min_coverage;
  return s.params.cls != IsometryClass::kIdentity && IsWholePartSymmetry(s, po);
}

bool GroupWhole(const SymmetryGroup& g, const std::vector<Symmetry>& syms,
                const MechanicalScoreOptions& o) {
  // A group of faces (revolution, extrusion) by its area; one of
  // symmetries by a whole-part member (its coverage is only the largest
  // member's).
  if (!g.faces.empty() && g.coverage >= o.min_coverage) return true;
  for (int32_t m : g.members)
    if (m >= 0 && m < static_cast<int32_t>(syms.size()) && Whole(syms[m], o)) return true;
  return false;
}

// What the detection found that the truth is compared with.
struct Found {
  const Detection& d;
  PartSymmetry summary;                // the whole-part summary
  std::vector<const Symmetry*> whole;  // the whole-part symmetries
  // Rotations the detection has: whole-part rotations, and compositions of
  // two whole-part mirrors (a rotation by twice their angle about their
  // line; core/part_symmetry.h counts those too).
  std::vector<IsometryParams> rotations;
};

Found FindWholePart(const Detection& d, const Vec3& center, double diagonal,
                    const MechanicalScoreOptions& o) {
  PartSymmetryOptions po;
  po.min_coverage = o.min_coverage;
  Found f{d, WholePartSymmetry(d.symmetries, d.groups, diagonal, po), {}, {}};
  for (const Symmetry& s : d.symmetries)
    if (Whole(s, o)) f.whole.push_back(&s);
  std::vector<RigidTransform> rotations;
  for (const Symmetry* s : f.whole)
    if (s->params.cls == IsometryClass::kRotation) rotations.push_back(s->transform);
  for (size_t i = 0; i < f.whole.size(); ++i)
    for (size_t j = i + 1; j < f.whole.size(); ++j)
      if (f.whole[i]->params.cls == IsometryClass::kReflection &&
          f.whole[j]->params.cls == IsometryClass::kReflection)
        rotations.push_back(f.whole[i]->transform.Compose(f.whole[j]->transform));
  ClassifyOptions co;
  co.zero_angle = 1e-3;
  co.zero_shift = 1e-3;
  for (const RigidTransform& t : rotations) {
    const IsometryParams p = ClassifyIsometry(t, center, diagonal, co);
    if (p.cls == IsometryClass::kRotation) f.rotations.push_back(p);
  }
  return f;
}

// A whole-part mirror within the tolerance of `m`.
bool MirrorFound(const TrueMirror& m, const Found& f, const Vec3& center, double diagonal,
                 double tolerance) {
  const RigidTransform t = RigidTransform::Mirror(m.normal, m.point);
  for (const Symmetry* s : f.whole)
    if (s->params.cls == IsometryClass::kReflection &&
        IsometryGap(s->transform, t, center, diagonal) < tolerance)
      return true;
  return false;
}

// The true axis `a` is found: an axis of order n by a rotation generating
// order n about it, by a whole-part cyclic or dihedral group of order n on
// it, or by the summary's principal axis; a continuous axis by a whole-part
// revolution group on it or by the summary.
bool AxisFound(const TrueAxis& a, const Found& f, const Matcher& match,
               const MechanicalScoreOptions& o) {
  const Detection& d = f.d;
  const PartSymmetry& summary = f.summary;
  auto on_axis = [&](const Vec3& p, const Vec3& dir) {
    return match.SameLine(p, dir, a.point, a.direction);
  };
  if (a.order == 0) {
    for (const SymmetryGroup& g : d.groups)
      if (g.type == GroupType::kRevolution && GroupWhole(g, d.symmetries, o) &&
          on_axis(g.axis_point, g.axis_direction))
        return true;
    return summary.order == 0 && on_axis(summary.axis_point, summary.axis_direction);
  }
  for (const IsometryParams& p : f.rotations)
    if (on_axis(p.axis_point, p.axis_direction) && match.GeneratesOrder(p.angle, a.order))
      return true;
  for (const SymmetryGroup& g : d.groups)
    if ((g.type == GroupType::kCyclic || g.type == GroupType::kDihedral) && g.order == a.order &&
        GroupWhole(g, d.symmetries, o) && on_axis(g.axis_point, g.axis_direction))
      return true;
  return summary.order == a.order && on_axis(summary.axis_point, summary.axis_direction);
}

// False whole-part symmetries and groups: counted and noted in `out`.
void ScoreFalse(const MechanicalTruth& truth, const Found& f, const Vec3& center,
                double diagonal, const Matcher& match, const MechanicalScoreOptions& o,
                PartScore& out) {
  for (const Symmetry* s : f.whole) {
    ++out.whole_part;
    if (InTrueGroup(truth, s->transform, center, diagonal, o.tolerance)) continue;
    ++out.false_symmetries;
    out.notes.push_back(absl::StrFormat("false: #%d %s (angle %.2f deg), coverage %.3f", s->id,
                                        IsometryClassName(s->params.cls),
                                        s->params.angle * 180 / M_PI, s->coverage));
  }
  for (const SymmetryGroup& g : f.d.groups) {
    if (g.type != GroupType::kRevolution && g.type != GroupType::kExtrusion) continue;
    // Whole-part as the summary takes it: by its face coverage or by a
    // member symmetry that covers the part.
    if (!GroupWhole(g, f.d.symmetries, o)) continue;
    ++out.whole_part;
    bool ok = false;
    if (g.type == GroupType::kRevolution && truth.continuous_axis && !truth.axes.empty())
      ok = match.SameLine(g.axis_point, g.axis_direction, truth.axes[0].point, truth.axes[0].direction);
    if (ok) continue;
    ++out.false_symmetries;
    out.notes.push_back(absl::StrFormat("false: %s group about %s, coverage %.3f",
                                        GroupTypeName(g.type), V(g.axis_direction), g.coverage));
  }
}

}  // namespace

PartScore ScoreMechanical(const std::string& name, const std::string& family,
                          const MechanicalTruth& truth, const Detection& d, const Vec3& center,
                          double diagonal, const MechanicalScoreOptions& o) {
  PartScore out;
  out.name = name;
  out.family = family;
  out.true_schoenflies = truth.schoenflies;
  out.truncated = d.validation_truncated;
  const Found found = FindWholePart(d, center, diagonal, o);
  out.found_schoenflies = found.summary.schoenflies;
  out.schoenflies_match = found.summary.schoenflies == truth.schoenflies;
  const Matcher match{center, diagonal, o};

  out.true_mirrors = static_cast<int>(truth.mirrors.size());
  for (const TrueMirror& m : truth.mirrors) {
    const bool hit = MirrorFound(m, found, center, diagonal, o.tolerance);
    out.found_mirrors += hit;
    if (!hit)
      out.notes.push_back(
          absl::StrCat("missed mirror: normal ", V(m.normal), " through ", V(m.point)));
  }
  out.true_axes = static_cast<int>(truth.axes.size());
  for (const TrueAxis& a : truth.axes) {
    const bool hit = AxisFound(a, found, match, o);
    out.found_axes += hit;
    if (!hit)
      out.notes.push_back(absl::StrCat("missed axis of order ", a.order == 0 ? "inf" : absl::StrCat(a.order),
                                       ": ", V(a.direction), " through ", V(a.point)));
  }
  ScoreFalse(truth, found, center, diagonal, match, o, out);
  if (!out.schoenflies_match)
    out.notes.push_back(absl::StrCat("Schoenflies ", out.found_schoenflies, ", true ", truth.schoenflies));
  return out;
}

double FamilyTotals::MirrorRecall() const {
  return true_mirrors == 0 ? 1.0 : static_cast<double>(found_mirrors) / true_mirrors;
}
double FamilyTotals::AxisRecall() const {
  return true_axes == 0 ? 1.0 : static_cast<double>(found_axes) / true_axes;
}
double FamilyTotals::Recall() const {
  const int t = true_mirrors + true_axes;
  return t == 0 ? 1.0 : static_cast<double>(found_mirrors + found_axes) / t;
}
double FamilyTotals::MedianMs() const {
  if (ms.empty()) return 0.0;
  std::vector<double> v = ms;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double FamilyTotals::MaxMs() const {
  return ms.empty() ? 0.0 : *std::max_element(ms.begin(), ms.end());
}

std::map<std::string, FamilyTotals> Totals(const std::vector<PartScore>& scores) {
  std::map<std::string, FamilyTotals> out;
  for (const PartScore& s : scores)
    for (const std::string& key : {s.family, std::string("all")}) {
      FamilyTotals& t = out[key];
      ++t.parts;
      t.true_mirrors += s.true_mirrors;
      t.found_mirrors += s.found_mirrors;
      t.true_axes += s.true_axes;
      t.found_axes += s.found_axes;
      t.false_symmetries += s.false_symmetries;
      t.parts_with_false += s.false_symmetries > 0;
      t.schoenflies_match += s.schoenflies_match;
      t.truncated += s.truncated;
      t.ms.push_back(s.detect_ms);
    }
  return out;
}

namespace {

absl::StatusOr<Vec3> ParseVec(absl::string_view text, const std::string& where) {
  const std::vector<std::string> parts = absl::StrSplit(text, ',');
  if (parts.size() != 3) return absl::InvalidArgumentError(absl::StrCat(where, ": expected x,y,z in '", text, "'"));
  Vec3 v;
  for (int i = 0; i < 3; ++i)
    if (!absl::SimpleAtod(parts[i], &v[i]))
      return absl::InvalidArgumentError(absl::StrCat(where, ": not a number '", parts[i], "'"));
  return v;
}

}  // namespace

absl::StatusOr<std::vector<OcctTruthLine>> ParseOcctTruth(const std::string& text) {
  std::vector<OcctTruthLine> out;
  int line_no = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_no;
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line[0] == '#') continue;
    const std::string where = absl::StrCat("line ", line_no);
    const std::vector<std::string> cols = absl::StrSplit(line, '\t');
    if (cols.size() < 4)
      return absl::InvalidArgumentError(absl::StrCat(where, ": expected 4 tab-separated columns"));
    OcctTruthLine t;
    t.model = cols[0];
    t.schoenflies = cols[1];
    if (cols[2] != "-")
      for (absl::string_view item : absl::StrSplit(cols[2], ';')) {
        if (absl::ConsumePrefix(&item, "inv@")) {
          absl::StatusOr<Vec3> c = ParseVec(item, where);
          if (!c.ok()) return c.status();
          t.generators.push_back({-Mat3::Identity(), 2.0 * *c});
          continue;
        }
        const std::vector<std::string> pn = absl::StrSplit(item, '/');
        if (pn.size() != 2)
          return absl::InvalidArgumentError(absl::StrCat(where, ": a mirror is point/normal, got '", item, "'"));
        absl::StatusOr<Vec3> p = ParseVec(pn[0], where), n = ParseVec(pn[1], where);
        if (!p.ok()) return p.status();
        if (!n.ok()) return n.status();
        if (n->norm() < 1e-12) return absl::InvalidArgumentError(absl::StrCat(where, ": zero normal"));
        t.generators.push_back(RigidTransform::Mirror(*n, *p));
      }
    if (cols[3] != "-")
      for (absl::string_view item : absl::StrSplit(cols[3], ';')) {
        const std::vector<std::string> pdn = absl::StrSplit(item, '/');
        int order = 0;
        if (pdn.size() != 3 || !absl::SimpleAtoi(pdn[2], &order) || order < 0 || order == 1)
          return absl::InvalidArgumentError(
              absl::StrCat(where, ": an axis is point/direction/order (order 0 or >= 2), got '", item, "'"));
        absl::StatusOr<Vec3> p = ParseVec(pdn[0], where), d = ParseVec(pdn[1], where);
        if (!p.ok()) return p.status();
        if (!d.ok()) return d.status();
        if (d->norm() < 1e-12) return absl::InvalidArgumentError(absl::StrCat(where, ": zero direction"));
        if (order == 0) {
          if (t.continuous)
            return absl::InvalidArgumentError(absl::StrCat(where, ": more than one continuous axis"));
          t.continuous = true;
          t.continuous_axis = {*p, d->normalized(), 0};
        } else {
          t.generators.push_back(RigidTransform::Rotation(*d, 2 * M_PI / order, *p));
        }
      }
    if (cols.size() >= 5 && !absl::SimpleAtod(cols[4], &t.tolerance))
      return absl::InvalidArgumentError(absl::StrCat(where, ": TOL is not a number '", cols[4], "'"));
    out.push_back(t);
  }
  return out;
}

absl::StatusOr<MechanicalTruth> OcctTruth(const OcctTruthLine& line, const Vec3& center,
                                          double diagonal) {
  MechanicalTruth t;
  t.schoenflies = line.schoenflies;
  absl::StatusOr<std::vector<RigidTransform>> elements =
      GroupClosure(line.generators, diagonal, 512, 1e-6);
  if (!elements.ok())
    return absl::InvalidArgumentError(absl::StrCat(line.model, ": ", elements.status().message()));
  t.elements = *elements;
  if (line.continuous) {
    t.continuous_axis = true;
    t.axes.push_back(line.continuous_axis);
  }
  DeriveTruthLists(t, center, diagonal);
  return t;
}

}  // namespace isodex::cli
