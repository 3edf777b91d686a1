#include "indexer/model_precheck.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

using Fields = std::vector<absl::string_view>;

// Numbers: a token that parses whole as a double must be finite and at
// most kMaxModelNumber in magnitude. Nothing else in the token counts.
std::optional<std::string> ExtremeNumber(absl::string_view token) {
  if (token.empty() || token.size() > 64) return std::nullopt;
  const char c = token[0];
  if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.' ||
        c == 'i' || c == 'I' || c == 'n' || c == 'N'))
    return std::nullopt;
  const std::string text(token);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size()) return std::nullopt;  // not a number
  if (std::isfinite(v) && std::abs(v) <= kMaxModelNumber && errno != ERANGE) return std::nullopt;
  if (errno == ERANGE && std::abs(v) < 1.0) return std::nullopt;  // underflow: a tiny number
  return absl::StrCat("the number ", token, " is beyond any model (magnitude above ",
                      kMaxModelNumber, " or not finite)");
}

// --- BREP text (BRepTools_ShapeSet, format versions 1 to 3) ---

// "2C2" (an index glued to a continuity, as BRepTools writes it) -> "2", "C2".
Fields SplitFields(absl::string_view line) {
  Fields out;
  for (absl::string_view t : absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty())) {
    size_t digits = 0;
    while (digits < t.size() && std::isdigit(static_cast<unsigned char>(t[digits]))) ++digits;
    if (digits > 0 && digits + 2 == t.size() && (t[digits] == 'C' || t[digits] == 'G')) {
      out.push_back(t.substr(0, digits));
      out.push_back(t.substr(digits));
    } else {
      out.push_back(t);
    }
  }
  return out;
}

struct BrepCounts {
  std::map<std::string, int64_t, std::less<>> sections;
  int64_t Of(absl::string_view name) const {
    auto it = sections.find(name);
    return it == sections.end() ? 0 : it->second;
  }
};

class BrepCheck {
 public:
  explicit BrepCheck(absl::string_view bytes) : bytes_(bytes) {
    for (absl::string_view l : absl::StrSplit(bytes, '\n')) lines_.push_back(l);
  }
  std::optional<std::string> Run();

 private:
  std::optional<std::string> Sections(size_t* tshapes_line);
  std::optional<std::string> Shapes(size_t first);
  std::optional<std::string> Geometry(absl::string_view type, const std::vector<Fields>& lines);
  std::optional<std::string> Index(absl::string_view field, absl::string_view section,
                                   absl::string_view what);
  std::optional<std::string> SubShapes(const Fields& refs);

  absl::string_view bytes_;
  std::vector<absl::string_view> lines_;
  BrepCounts counts_;
  int64_t shapes_ = 0;
};

constexpr const char* kBrepSections[] = {
    "Locations", "Curve2ds",       "Curves", "Polygon3D", "PolygonOnTriangulations",
    "Surfaces",  "Triangulations", "TShapes"};

std::optional<std::string> BrepCheck::Sections(size_t* tshapes_line) {
  size_t next = 0;  // the section expected next
  size_t offset = 0;
  for (size_t i = 0; i < lines_.size(); offset += lines_[i].size() + 1, ++i) {
    const Fields f = SplitFields(lines_[i]);
    if (f.size() != 2) continue;
    size_t s = next;
    while (s < std::size(kBrepSections) && f[0] != kBrepSections[s]) ++s;
    if (s == std::size(kBrepSections)) continue;
    if (s != next && absl::string_view(kBrepSections[next]) != "Polygon3D" &&
        absl::string_view(kBrepSections[next]) != "PolygonOnTriangulations")
      return absl::StrCat("BREP section ", kBrepSections[next], " is missing");
    int64_t n = 0;
    const uint64_t left = bytes_.size() - std::min(bytes_.size(), offset + lines_[i].size());
    if (!absl::SimpleAtoi(f[1], &n) || n < 0 || static_cast<uint64_t>(n) > left / 2)
      return absl::StrCat("BREP section ", f[0], " declares ", f[1], " entries; the ", left,
                          " bytes after it can hold at most ", left / 2);
    counts_.sections[std::string(f[0])] = n;
    next = s + 1;
    if (f[0] == "TShapes") {
      *tshapes_line = i + 1;
      return std::nullopt;
    }
  }
  return std::string(
      "not a readable OpenCASCADE BREP file: it has no TShapes section (truncated?)");
}

std::optional<std::string> BrepCheck::Index(absl::string_view field, absl::string_view section,
                                            absl::string_view what) {
  int64_t v = 0;
  const int64_t count = section == "TShapes" ? shapes_ : counts_.Of(section);
  if (absl::SimpleAtoi(field, &v) && v >= 0 && v <= count) return std::nullopt;
  return absl::StrCat("a shape names ", what, " ", field, "; the file has ", count);
}

// The geometry lines of one shape (before its flags line).
std::optional<std::string> BrepCheck::Geometry(absl::string_view type,
                                               const std::vector<Fields>& g) {
  auto need = [](const Fields& f, size_t n) { return f.size() >= n; };
  auto bad = [&](const Fields& f) {
    return absl::StrCat("unknown or short ", type, " representation '",
                        f.empty() ? "" : std::string(f[0]), "'");
  };
  if (type == "Fa") {
    if (g.empty() || !need(g[0], 4)) return absl::StrCat("short face line");
    if (auto e = Index(g[0][2], "Surfaces", "surface")) return e;
    if (auto e = Index(g[0][3], "Locations", "location")) return e;
    if (g.size() > 1 && (!need(g[1], 2) || g[1][0] != "2")) return bad(g[1]);
    if (g.size() > 1) return Index(g[1][1], "Triangulations", "triangulation");
    return std::nullopt;
  }
  if (type != "Ve" && type != "Ed") return std::nullopt;
  const bool vertex = type == "Ve";
  const size_t first = vertex ? 2 : 1;  // tolerance (and point) first
  if (g.size() <= first) return absl::StrCat("truncated ", type, " geometry");
  const Fields& end = g.back();
  if (vertex ? !(end.size() == 2 && end[0] == "0" && end[1] == "0")
             : !(end.size() == 1 && end[0] == "0"))
    return absl::StrCat(type, " geometry without its end mark");
  for (size_t i = first; i + 1 < g.size(); ++i) {
    const Fields& f = g[i];
    std::optional<std::string> e;
    const absl::string_view code = f.empty() ? "" : f[0];
    if (vertex && code == "1" && need(f, 4)) {
      if (!(e = Index(f[2], "Curves", "curve"))) e = Index(f[3], "Locations", "location");
    } else if (vertex && code == "2" && need(f, 5)) {
      if (!(e = Index(f[2], "Curve2ds", "curve")) && !(e = Index(f[3], "Surfaces", "surface")))
        e = Index(f[4], "Locations", "location");
    } else if (vertex && code == "3" && need(f, 5)) {
      if (!(e = Index(f[3], "Surfaces", "surface"))) e = Index(f[4], "Locations", "location");
    } else if (!vertex && code == "1" && need(f, 5)) {
      if (!(e = Index(f[1], "Curves", "curve"))) e = Index(f[2], "Locations", "location");
    } else if (!vertex && code == "2" && need(f, 6)) {
      if (!(e = Index(f[1], "Curve2ds", "curve")) && !(e = Index(f[2], "Surfaces", "surface")))
        e = Index(f[3], "Locations", "location");
    } else if (!vertex && code == "3" && need(f, 8)) {
      if (!(e = Index(f[1], "Curve2ds", "curve")) && !(e = Index(f[2], "Curve2ds", "curve")) &&
          !(e = Index(f[4], "Surfaces", "surface")))
        e = Index(f[5], "Locations", "location");
    } else if (!vertex && code == "4" && need(f, 6)) {
      if (!(e = Index(f[2], "Surfaces", "surface")) &&
          !(e = Index(f[3], "Locations", "location")) && !(e = Index(f[4], "Surfaces", "surface")))
        e = Index(f[5], "Locations", "location");
    } else if (!vertex && code == "5" && need(f, 3)) {
      if (!(e = Index(f[1], "Polygon3D", "polygon"))) e = Index(f[2], "Locations", "location");
    } else if (!vertex && code == "6" && need(f, 4)) {
      if (!(e = Index(f[1], "PolygonOnTriangulations", "polygon")) &&
          !(e = Index(f[2], "Triangulations", "triangulation")))
        e = Index(f[3], "Locations", "location");
    } else if (!vertex && code == "7" && need(f, 5)) {
      if (!(e = Index(f[1], "PolygonOnTriangulations", "polygon")) &&
          !(e = Index(f[2], "PolygonOnTriangulations", "polygon")) &&
          !(e = Index(f[3], "Triangulations", "triangulation")))
        e = Index(f[4], "Locations", "location");
    } else {
      return bad(f);
    }
    if (e) return e;
  }
  return std::nullopt;
}

// "+9 0 -9 1 *": oriented shape numbers and their locations, then "*".
std::optional<std::string> BrepCheck::SubShapes(const Fields& refs) {
  if (refs.empty() || refs.back() != "*") return std::string("sub-shapes without their end mark");
  if (refs.size() % 2 != 1) return std::string("sub-shape without its location");
  for (size_t i = 0; i + 1 < refs.size(); i += 2) {
    const absl::string_view ref = refs[i];
    if (ref.size() < 2 || std::strchr("+-ie", ref[0]) == nullptr)
      return absl::StrCat("bad sub-shape '", ref, "'");
    if (auto e = Index(ref.substr(1), "TShapes", "sub-shape")) return e;
    if (auto e = Index(refs[i + 1], "Locations", "location")) return e;
  }
  return std::nullopt;
}

bool IsShapeType(absl::string_view s) {
  return s == "Ve" || s == "Ed" || s == "Wi" || s == "Fa" || s == "Sh" || s == "So" || s == "CS" ||
         s == "Co";
}

bool IsFlags(absl::string_view s) {
  return s.size() >= 6 && s.size() <= 8 && s.find_first_not_of("01") == absl::string_view::npos;
}

std::optional<std::string> BrepCheck::Shapes(size_t i) {
  shapes_ = counts_.Of("TShapes");
  int64_t found = 0;
  while (i < lines_.size() && found < shapes_) {
    const absl::string_view type = absl::StripAsciiWhitespace(lines_[i++]);
    if (type.empty()) continue;
    if (!IsShapeType(type))
      return absl::StrCat("BREP file declares ", shapes_, " shapes and holds ", found, " before '",
                          type.substr(0, 40), "'");
    ++found;
    std::vector<Fields> geometry;
    while (i < lines_.size() && !IsFlags(absl::StripAsciiWhitespace(lines_[i]))) {
      Fields f = SplitFields(lines_[i++]);
      if (!f.empty()) geometry.push_back(std::move(f));
    }
    if (i >= lines_.size()) break;
    if (auto e = Geometry(type, geometry)) return e;
    ++i;  // the flags
    Fields refs;
    while (i < lines_.size() && (refs.empty() || refs.back() != "*")) {
      const Fields f = SplitFields(lines_[i++]);
      refs.insert(refs.end(), f.begin(), f.end());
    }
    if (auto e = SubShapes(refs)) return e;
  }
  while (i < lines_.size() && absl::StripAsciiWhitespace(lines_[i]).empty()) ++i;
  if (found < shapes_ || i >= lines_.size())
    return absl::StrCat("BREP file declares ", shapes_, " shapes and holds ", found,
                        " complete ones (truncated or damaged)");
  // The root: one oriented shape and its location.
  Fields root = SplitFields(lines_[i]);
  if (root.size() != 2) return std::string("BREP file without its root shape");
  root.push_back("*");
  return SubShapes(root);
}

std::optional<std::string> BrepCheck::Run() {
  size_t first = 0;
  if (auto e = Sections(&first)) return e;
  return Shapes(first);
}

// --- STEP (ISO 10303-21) ---

// A parameter of an entity: a number, another atom, or a list.
struct StepValue {
  bool list = false;
  bool number = false;
  double value = 0.0;
  std::vector<StepValue> items;
};

class StepCheck {
 public:
  explicit StepCheck(absl::string_view bytes) : s_(bytes) {}
  std::optional<std::string> Run();

 private:
  // Skips blanks and comments.
  void Blank();
  // The parameters of the list starting at '(' (consumed), up to its ')'.
  std::optional<std::string> List(StepValue* out, int depth);
  std::optional<std::string> Atom(StepValue* out);
  std::optional<std::string> Instance();
  std::optional<std::string> CheckRecord(absl::string_view name, const StepValue& params);

  absl::string_view s_;
  size_t p_ = 0;
  // The B-spline curve or surface part of the current complex instance
  // (its knots part comes in a record of its own).
  std::vector<std::pair<std::string, StepValue>> records_;
};

void StepCheck::Blank() {
  while (p_ < s_.size()) {
    if (std::isspace(static_cast<unsigned char>(s_[p_]))) {
      ++p_;
    } else if (s_.compare(p_, 2, "/*") == 0) {
      const size_t e = s_.find("*/", p_ + 2);
      p_ = e == absl::string_view::npos ? s_.size() : e + 2;
    } else {
      return;
    }
  }
}

std::optional<std::string> StepCheck::Atom(StepValue* out) {
  Blank();
  if (p_ >= s_.size()) return std::string("truncated STEP file (it ends inside an entity)");
  const char c = s_[p_];
  if (c == '\'') {  // a string; '' inside is a quote
    for (++p_; p_ < s_.size(); ++p_)
      if (s_[p_] == '\'') {
        if (p_ + 1 < s_.size() && s_[p_ + 1] == '\'') {
          ++p_;
        } else {
          ++p_;
          return std::nullopt;
        }
      }
    return std::string("truncated STEP file (it ends inside a string)");
  }
  if (c == '(') {
    ++p_;
    return List(out, 1);
  }
  const size_t b = p_;
  while (p_ < s_.size() && std::strchr(",();=", s_[p_]) == nullptr &&
         !std::isspace(static_cast<unsigned char>(s_[p_])))
    ++p_;
  const absl::string_view token = s_.substr(b, p_ - b);
  if (token.empty())  // a stray ')', '=' or ';': no progress otherwise
    return absl::StrCat("unexpected '", s_.substr(p_, 1), "' in a STEP entity");
  if (auto e = ExtremeNumber(token)) return e;
  double v = 0;
  if (!token.empty() &&
      (std::isdigit(static_cast<unsigned char>(token[0])) || token[0] == '-' || token[0] == '+') &&
      absl::SimpleAtod(token, &v)) {
    out->number = true;
    out->value = v;
  }
  Blank();
  if (p_ < s_.size() && s_[p_] == '(') {  // a typed parameter NAME(...) or a record
    ++p_;
    StepValue inner;
    if (auto e = List(&inner, 1)) return e;
    if (!token.empty() && std::isalpha(static_cast<unsigned char>(token[0])))
      records_.push_back({std::string(token), std::move(inner)});
  }
  return std::nullopt;
}

std::optional<std::string> StepCheck::List(StepValue* out, int depth) {
  if (depth > 64) return std::string("STEP lists nested too deeply");
  out->list = true;
  while (true) {
    Blank();
    if (p_ >= s_.size()) return std::string("truncated STEP file (it ends inside a list)");
    if (s_[p_] == ')') {
      ++p_;
      return std::nullopt;
    }
    if (s_[p_] == ',') {
      ++p_;
      continue;
    }
    if (s_[p_] == ';') return std::string("STEP list not closed before ';'");
    StepValue v;
    if (s_[p_] == '(') {
      ++p_;
      if (auto e = List(&v, depth + 1)) return e;
    } else if (auto e = Atom(&v)) {
      return e;
    }
    out->items.push_back(std::move(v));
  }
}

// Control points: a list of n references, or (surfaces) of rows.
int64_t Count(const StepValue& v) { return v.list ? static_cast<int64_t>(v.items.size()) : -1; }

// A count for messages: the number as an integer, -1 when not a number.
int64_t Whole(const StepValue& v) {
  return v.number && std::abs(v.value) < 1e18 ? static_cast<int64_t>(v.value) : -1;
}

std::optional<std::string> KnotsOk(absl::string_view what, const StepValue& degree, int64_t poles,
                                   const StepValue& mults, const StepValue& knots) {
  if (!degree.number || degree.value < 1 || degree.value > kMaxBSplineDegree ||
      degree.value != std::floor(degree.value))
    return absl::StrCat(what, " of degree ", Whole(degree), " (OpenCASCADE reads 1 to ",
                        kMaxBSplineDegree, ")");
  if (!mults.list || !knots.list || mults.items.size() != knots.items.size())
    return absl::StrCat(what, ": knot multiplicities not one per knot");
  double sum = 0;
  for (const StepValue& m : mults.items) {
    if (!m.number || m.value < 1 || m.value > degree.value + 1)
      return absl::StrCat(what, ": a knot multiplicity of ", Whole(m), " for degree ",
                          Whole(degree));
    sum += m.value;
  }
  if (poles < 1 || sum > static_cast<double>(poles) + degree.value + 1)
    return absl::StrCat(what, ": knot multiplicities add up to ", static_cast<int64_t>(sum),
                        " for ", poles, " control points of degree ", Whole(degree));
  return std::nullopt;
}

std::optional<std::string> StepCheck::CheckRecord(absl::string_view name, const StepValue& p) {
  // The parameters without the leading name of a simple instance.
  const auto& a = p.items;
  const bool simple = name == "B_SPLINE_CURVE_WITH_KNOTS" || name == "B_SPLINE_SURFACE_WITH_KNOTS";
  const size_t o = simple ? 1 : 0;
  auto find = [&](absl::string_view n) -> const StepValue* {
    for (const auto& [rn, rv] : records_)
      if (rn == n) return &rv;
    return nullptr;
  };
  if (name == "B_SPLINE_CURVE_WITH_KNOTS") {
    const StepValue* curve = simple && a.size() >= 9 ? &p : find("B_SPLINE_CURVE");
    const size_t base = curve == &p ? o : 0;
    if (curve == nullptr || curve->items.size() < base + 2) return std::nullopt;
    const StepValue& mults = curve == &p ? a[o + 5] : (a.size() >= 2 ? a[0] : StepValue());
    const StepValue& knots = curve == &p ? a[o + 6] : (a.size() >= 2 ? a[1] : StepValue());
    return KnotsOk("a STEP B-spline curve", curve->items[base], Count(curve->items[base + 1]),
                   mults, knots);
  }
  if (name == "B_SPLINE_SURFACE_WITH_KNOTS") {
    const StepValue* surface = simple && a.size() >= 13 ? &p : find("B_SPLINE_SURFACE");
    const size_t base = surface == &p ? o : 0;
    if (surface == nullptr || surface->items.size() < base + 3) return std::nullopt;
    const size_t k = surface == &p ? o + 7 : 0;  // the multiplicities and knots
    if (a.size() < k + 4) return std::string("a STEP B-spline surface without its knots");
    const StepValue& grid = surface->items[base + 2];
    const int64_t rows = Count(grid);
    const int64_t columns = rows > 0 ? Count(grid.items[0]) : -1;
    for (const StepValue& row : grid.items)
      if (Count(row) != columns)
        return std::string("a STEP B-spline surface's control points are not a grid");
    if (auto e = KnotsOk("a STEP B-spline surface (u)", surface->items[base], rows, a[k], a[k + 2]))
      return e;
    return KnotsOk("a STEP B-spline surface (v)", surface->items[base + 1], columns, a[k + 1],
                   a[k + 3]);
  }
  return std::nullopt;
}

// "#N = NAME(...);" or "#N = (NAME(...) NAME(...));".
std::optional<std::string> StepCheck::Instance() {
  records_.clear();
  StepValue top;
  while (true) {
    Blank();
    if (p_ >= s_.size()) return std::string("truncated STEP file (it ends inside an entity)");
    if (s_[p_] == ';') {
      ++p_;
      break;
    }
    if (s_[p_] == '=' || s_[p_] == ',') {
      ++p_;
      continue;
    }
    StepValue v;
    if (auto e = Atom(&v)) return e;
  }
  for (const auto& [name, params] : records_)
    if (auto e = CheckRecord(name, params)) return e;
  return std::nullopt;
}

std::optional<std::string> StepCheck::Run() {
  const size_t data = s_.find("DATA;");
  if (data == absl::string_view::npos) return std::nullopt;  // the reader refuses it
  p_ = data + 5;
  while (true) {
    Blank();
    if (p_ >= s_.size() || s_.compare(p_, 7, "ENDSEC;") == 0) return std::nullopt;
    if (auto e = Instance()) return e;
  }
}

std::optional<std::string> NumbersOf(absl::string_view bytes) {
  for (absl::string_view t : absl::StrSplit(bytes, absl::ByAnyChar(" \t\r\n"), absl::SkipEmpty()))
    if (auto e = ExtremeNumber(t)) return e;
  return std::nullopt;
}

}  // namespace

absl::Status PrecheckModelBytes(std::string_view bytes_in, ModelFormat format,
                                std::string_view name) {
  const absl::string_view bytes = Sv(bytes_in);
  std::optional<std::string> problem;
  if (format == ModelFormat::kStep) {
    problem = StepCheck(bytes).Run();
  } else if (format == ModelFormat::kBrep &&
             (bytes.substr(0, 18) == "CASCADE Topology V" ||
              bytes.find("\nCASCADE Topology V") != absl::string_view::npos)) {
    problem = NumbersOf(bytes);
    if (!problem) problem = BrepCheck(bytes).Run();
  }
  if (!problem) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(Sv(name), ": refused before reading: ", *problem));
}

absl::Status PrecheckModelFile(const std::string& path) {
  const std::optional<ModelFormat> format = FormatFromExtension(path);
  if (!format || *format == ModelFormat::kIges) return absl::OkStatus();
  // What cannot be read as a file is left to BrepModel::Read's messages.
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return absl::OkStatus();
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::OkStatus();
  std::ostringstream text;
  text << in.rdbuf();
  return PrecheckModelBytes(text.str(), *format, path);
}

}  // namespace isodex
