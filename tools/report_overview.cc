#include "tools/report_overview.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "core/part_symmetry.h"

namespace isodex::cli {
namespace {

// Two elements look the same within this fraction of the diagonal and
// this angle.
constexpr double kSameLength = 0.02;
constexpr double kSameAngleDeg = 2.0;

struct ParsedGroup {
  std::string family;  // "C", "D", "S", or the polyhedral name
  int n = 0;           // 0: continuous (inf) or none
  bool continuous = false;
  std::string suffix;  // "", "v", "h", "d"
};

// "C_6v" -> {C, 6, v}; "D_inf_h" -> {D, inf, h}.
ParsedGroup ParseSchoenflies(const std::string& name) {
  ParsedGroup g;
  const size_t us = name.find('_');
  g.family = name.substr(0, us);
  if (us == std::string::npos) return g;
  std::string rest = name.substr(us + 1);
  if (rest.rfind("inf", 0) == 0) {
    g.continuous = true;
    rest = rest.substr(3);
    if (!rest.empty() && rest[0] == '_') rest = rest.substr(1);
  } else {
    size_t k = 0;
    while (k < rest.size() && std::isdigit(static_cast<unsigned char>(rest[k]))) ++k;
    g.n = k ? std::atoi(rest.substr(0, k).c_str()) : 0;
    rest = rest.substr(k);
  }
  g.suffix = rest;
  return g;
}

std::string CyclicWords(const ParsedGroup& g) {
  const std::string axis = absl::StrFormat("%d-fold axis", g.n);
  if (g.suffix.empty())
    return g.n == 2 ? "one 2-fold axis (a half-turn)" : absl::StrCat("one ", axis);
  if (g.suffix == "v") return absl::StrFormat("a %s and %d mirror planes through it", axis, g.n);
  if (g.suffix == "h") return absl::StrCat("a ", axis, " and a mirror plane across it");
  return "";
}

std::string DihedralWords(const ParsedGroup& g) {
  const std::string base =
      absl::StrFormat("a %d-fold axis, %d half-turn axes across it", g.n, g.n);
  if (g.suffix.empty()) return absl::StrFormat("a %d-fold axis and %d half-turn axes across it",
                                               g.n, g.n);
  if (g.suffix == "h") return absl::StrFormat("%s and %d mirror planes", base, g.n + 1);
  if (g.suffix == "d") return absl::StrFormat("%s and %d mirror planes between them", base, g.n);
  return "";
}

std::string ContinuousWords(const ParsedGroup& g) {
  if (g.family == "C" && g.suffix.empty()) return "an axis of revolution";
  if (g.family == "C" && g.suffix == "v") return "an axis of revolution, every plane through it a mirror";
  if (g.family == "C" && g.suffix == "h") return "an axis of revolution and a mirror plane across it";
  if (g.family == "D") return "an axis of revolution, every plane through it and the one across it a mirror";
  return "";
}

// Words for the polyhedral groups, empty for the others.
std::string PolyhedralWords(const std::string& name) {
  static const std::map<std::string, std::string> kWords = {
      {"T", "the rotations of a regular tetrahedron"},
      {"T_d", "the symmetries of a regular tetrahedron"},
      {"T_h", "the rotations of a regular tetrahedron and a centre of inversion"},
      {"O", "the rotations of a cube"},
      {"O_h", "the symmetries of a cube"},
      {"I", "the rotations of a regular icosahedron"},
      {"I_h", "the symmetries of a regular icosahedron"}};
  const auto it = kWords.find(name);
  return it == kWords.end() ? "" : it->second;
}

}  // namespace

std::string PointGroupWords(const std::string& schoenflies) {
  if (schoenflies == "C_1") return "no symmetry of the whole part";
  if (schoenflies == "C_s") return "one mirror plane";
  if (schoenflies == "C_i") return "a centre of inversion";
  if (std::string w = PolyhedralWords(schoenflies); !w.empty()) return w;
  const ParsedGroup g = ParseSchoenflies(schoenflies);
  std::string words;
  if (g.continuous) {
    words = ContinuousWords(g);
  } else if (g.n >= 2 && g.family == "C") {
    words = CyclicWords(g);
  } else if (g.n >= 2 && g.family == "D") {
    words = DihedralWords(g);
  } else if (g.n >= 2 && g.family == "S" && g.suffix.empty()) {
    words = absl::StrFormat("a %d-fold rotoreflection axis", g.n);
  }
  return words.empty() ? schoenflies : words;
}

std::string_view ItemStateName(ItemState s) {
  switch (s) {
    case ItemState::kShown: return "shown";
    case ItemState::kInLead: return "in_lead";
    case ItemState::kSameElement: return "same_element";
    case ItemState::kSameSource: return "same_source";
    case ItemState::kSmall: return "small";
    case ItemState::kBeyondLimit: return "beyond_limit";
  }
  return "small";
}

namespace {

// The label of the principal axis: "C6", "C∞", "S4".
std::string PrincipalLabel(const PartSymmetry& whole) {
  if (whole.order == 0) return "C\u221e";
  if (whole.schoenflies.rfind("S_", 0) == 0) return absl::StrCat("S", 2 * whole.order);
  return absl::StrCat("C", whole.order);
}

// The element drawn for generator `s` of the whole part, or none (a
// rotation about the principal axis, already drawn).
std::optional<SceneElement> GeneratorElement(const Symmetry& s, const Box3& box,
                                             const std::vector<SceneElement>& drawn) {
  const IsometryParams& p = s.params;
  SceneElement e;
  switch (p.cls) {
    case IsometryClass::kReflection:
      e = PlaneInBox(box, p.plane_point, p.plane_normal, "mirror");
      break;
    case IsometryClass::kRotation:
      e = AxisLine(box, p.axis_point, p.axis_direction, ShortRotationLabel(p.angle));
      break;
    case IsometryClass::kRotoreflection:
      if (std::abs(p.angle - M_PI) < 0.01) {  // an inversion: its centre
        e = AxisLine(box, p.axis_point, p.axis_direction, "i");
        e.from = e.to = p.axis_point;
      } else {
        e = AxisLine(box, p.axis_point, p.axis_direction,
                     absl::StrCat("S", std::lround(2 * M_PI / std::max(p.angle, 1e-6))));
      }
      break;
    default:
      return std::nullopt;
  }
  const double tol = kSameLength * std::max(box.Diagonal(), 1e-9);
  for (const SceneElement& d : drawn)
    if (SameElement(d, e, tol, kSameAngleDeg)) return std::nullopt;
  return e;
}

LeadVisual LeadOf(const ModelInfo& info, const Detection& d) {
  const PartSymmetry whole = WholePartSymmetry(d.symmetries, d.groups, info.diagonal);
  LeadVisual lead;
  lead.schoenflies = whole.schoenflies;
  lead.words = PointGroupWords(whole.schoenflies);
  lead.order = whole.order;
  lead.generators = whole.generators;
  lead.coverage = whole.coverage;
  for (const Symmetry& s : d.symmetries)
    if (IsWholePartSymmetry(s)) lead.members.push_back(s.id);
  if (whole.order != 1)
    lead.elements.push_back(
        AxisLine(info.bbox, whole.axis_point, whole.axis_direction, PrincipalLabel(whole)));
  for (int32_t g : whole.generators) {
    if (g < 0 || g >= static_cast<int32_t>(d.symmetries.size())) continue;
    if (std::optional<SceneElement> e = GeneratorElement(d.symmetries[g], info.bbox, lead.elements))
      lead.elements.push_back(*std::move(e));
  }
  return lead;
}

std::string ClassType(IsometryClass c) {
  return absl::StrReplaceAll(std::string(IsometryClassName(c)), {{"_", " "}});
}

// The short label drawn beside a symmetry's element.
std::string SymmetryShortLabel(const Symmetry& s) {
  const IsometryParams& p = s.params;
  switch (p.cls) {
    case IsometryClass::kReflection: return "mirror";
    case IsometryClass::kGlideReflection: return "glide";
    case IsometryClass::kRotation: return ShortRotationLabel(p.angle);
    case IsometryClass::kScrew: return "screw";
    case IsometryClass::kRotoreflection:
      return absl::StrFormat("S %.4g\u00b0", p.angle * 180.0 / M_PI);
    case IsometryClass::kTranslation: return absl::StrFormat("%.4g mm", p.translation.norm());
    default: return ClassType(p.cls);
  }
}

std::string GroupShortLabel(const SymmetryGroup& g) {
  switch (g.type) {
    case GroupType::kCyclic: return absl::StrCat("C", g.order);
    case GroupType::kDihedral: return absl::StrCat("D", g.order);
    case GroupType::kRevolution: return "C\u221e";
    case GroupType::kExtrusion: return "extrusion";
    case GroupType::kLinearPattern: return absl::StrCat("x", g.order);
    case GroupType::kMirror: return "mirror";
  }
  return std::string(GroupTypeName(g.type));
}

std::string GroupType_(const SymmetryGroup& g) {
  if (g.type == GroupType::kLinearPattern) return "linear pattern";
  return absl::StrCat(std::string(GroupTypeName(g.type)), " group");
}

void AddFaces(const std::vector<int32_t>& faces, std::set<int32_t>& out) {
  out.insert(faces.begin(), faces.end());
}

OverviewItem SymmetryItem(const Symmetry& s, const ElementsOf& visual) {
  OverviewItem item;
  item.kind = OverviewItem::Kind::kSymmetry;
  item.index = s.id;
  item.key = absl::StrCat("s", s.id);
  item.coverage = s.coverage;
  item.source = s.id;
  item.type = ClassType(s.params.cls);
  item.label = SymmetryShortLabel(s);
  item.title = absl::StrCat("#", s.id, " ", visual.label);
  std::set<int32_t> faces;
  AddFaces(s.patch_a.faces, faces);
  AddFaces(s.patch_b.faces, faces);
  item.faces.assign(faces.begin(), faces.end());
  item.elements = visual.elements;
  return item;
}

// A group's item; its coverage and faces leave out its whole-part members
// (the lead stands for them). kInLead when it has no other member.
OverviewItem GroupItem(const SymmetryGroup& g, int32_t index, const ElementsOf& visual,
                       const Detection& d, const std::set<int32_t>& whole) {
  OverviewItem item;
  item.kind = OverviewItem::Kind::kGroup;
  item.index = index;
  item.key = absl::StrCat("g", index);
  item.type = GroupType_(g);
  item.label = GroupShortLabel(g);
  item.title = absl::StrCat("G", index, " ", visual.label);
  if (g.type == GroupType::kLinearPattern)
    absl::StrAppend(&item.title, absl::StrFormat(", step %.4g mm", g.step.norm()));
  std::set<int32_t> faces(g.faces.begin(), g.faces.end());
  item.coverage = g.faces.empty() ? 0.0 : g.coverage;
  int others = 0;
  for (int32_t m : g.members) {
    if (m < 0 || m >= static_cast<int32_t>(d.symmetries.size()) || whole.count(m)) continue;
    ++others;
    if (d.symmetries[m].coverage > item.coverage) {
      item.coverage = d.symmetries[m].coverage;
      item.source = m;
    }
    AddFaces(d.symmetries[m].patch_a.faces, faces);
    AddFaces(d.symmetries[m].patch_b.faces, faces);
  }
  if (!g.members.empty() && others == 0 && g.faces.empty()) {
    item.state = ItemState::kInLead;
    for (int32_t m : g.members)
      if (m >= 0 && m < static_cast<int32_t>(d.symmetries.size()))
        item.coverage = std::max(item.coverage, d.symmetries[m].coverage);
  }
  item.faces.assign(faces.begin(), faces.end());
  item.elements = visual.elements;
  return item;
}

// Every group, and every symmetry in no group, by decreasing coverage
// (groups first on ties).
std::vector<OverviewItem> ItemsOf(const Detection& d, const LeadVisual& lead,
                                  const std::vector<ElementsOf>& symmetries,
                                  const std::vector<ElementsOf>& groups) {
  const std::set<int32_t> whole(lead.members.begin(), lead.members.end());
  std::vector<bool> grouped(d.symmetries.size(), false);
  std::vector<OverviewItem> items;
  for (size_t gi = 0; gi < d.groups.size() && gi < groups.size(); ++gi) {
    for (int32_t m : d.groups[gi].members)
      if (m >= 0 && m < static_cast<int32_t>(grouped.size())) grouped[m] = true;
    items.push_back(GroupItem(d.groups[gi], static_cast<int32_t>(gi), groups[gi], d, whole));
  }
  for (const Symmetry& s : d.symmetries) {
    if (grouped[s.id] || s.id >= static_cast<int32_t>(symmetries.size())) continue;
    items.push_back(SymmetryItem(s, symmetries[s.id]));
    if (whole.count(s.id)) items.back().state = ItemState::kInLead;
  }
  std::stable_sort(items.begin(), items.end(), [](const OverviewItem& a, const OverviewItem& b) {
    if (a.coverage != b.coverage) return a.coverage > b.coverage;
    return a.kind == OverviewItem::Kind::kGroup && b.kind == OverviewItem::Kind::kSymmetry;
  });
  return items;
}

struct Locus {
  SceneElement element;
  int32_t owner;  // item index, -1 for the lead
};

// Sets each item's state, rank and palette; returns the shown items.
std::vector<int32_t> Rank(const OverviewOptions& options, double diagonal,
                          const std::vector<SceneElement>& lead_loci,
                          std::vector<OverviewItem>& items) {
  std::vector<Locus> loci;
  for (const SceneElement& e : lead_loci) loci.push_back({e, -1});
  const double tol = kSameLength * std::max(diagonal, 1e-9);
  std::vector<int32_t> shown;
  std::map<int32_t, int32_t> sources;  // symmetry -> the shown item it gave its coverage
  int hidden = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    OverviewItem& item = items[i];
    if (item.state == ItemState::kInLead) {
      item.palette = 0;
      continue;
    }
    std::optional<int32_t> same;
    if (!item.elements.empty())
      for (const Locus& l : loci)
        if (SameElement(l.element, item.elements[0], tol, kSameAngleDeg)) {
          same = l.owner;
          break;
        }
    if (options.show_all) {
      item.state = ItemState::kShown;
    } else if (item.coverage < options.min_coverage) {
      item.state = ItemState::kSmall;
    } else if (same) {
      item.state = ItemState::kSameElement;
      item.same_as = *same;
    } else if (item.source >= 0 && sources.count(item.source)) {
      item.state = ItemState::kSameSource;
      item.same_as = sources[item.source];
    } else if (static_cast<int32_t>(shown.size()) >= options.max_shown) {
      item.state = ItemState::kBeyondLimit;
    } else {
      item.state = ItemState::kShown;
    }
    if (item.state == ItemState::kShown) {
      shown.push_back(static_cast<int32_t>(i));
      item.rank = static_cast<int32_t>(shown.size());
      item.palette = 1 + (item.rank - 1) % 8;
      if (item.source >= 0) sources.emplace(item.source, static_cast<int32_t>(i));
      for (const SceneElement& e : item.elements) loci.push_back({e, static_cast<int32_t>(i)});
    } else {
      item.palette = 1 + hidden++ % 8;
    }
  }
  return shown;
}

std::string Percent(double fraction) { return absl::StrFormat("%.4g%%", 100 * fraction); }

// "each under 10% of the area", or the reasons counted when they differ.
std::string CollapsedDetail(const std::vector<int32_t>& members,
                            const std::vector<OverviewItem>& items,
                            const OverviewOptions& options) {
  std::map<ItemState, int> count;
  for (int32_t i : members) ++count[items[i].state];
  auto phrase = [&](ItemState s) -> std::string {
    switch (s) {
      case ItemState::kSmall: return absl::StrCat("under ", Percent(options.min_coverage), " of the area");
      case ItemState::kSameElement: return "on an element already drawn";
      case ItemState::kSameSource: return "sharing the largest symmetry of an item drawn";
      case ItemState::kBeyondLimit: return absl::StrCat("past the first ", options.max_shown, " drawn");
      default: return "";
    }
  };
  if (count.size() == 1)
    return absl::StrCat(members.size() > 1 ? "each " : "", phrase(count.begin()->first));
  std::vector<std::string> parts;
  for (const auto& [state, n] : count) parts.push_back(absl::StrCat(n, " ", phrase(state)));
  return absl::StrJoin(parts, ", ");
}

std::vector<CollapsedKind> Collapse(const std::vector<OverviewItem>& items,
                                    const OverviewOptions& options) {
  std::vector<CollapsedKind> kinds;
  std::map<std::string, size_t> by_type;
  for (size_t i = 0; i < items.size(); ++i) {
    const ItemState s = items[i].state;
    if (s == ItemState::kShown || s == ItemState::kInLead) continue;
    auto [it, added] = by_type.emplace(items[i].type, kinds.size());
    if (added) kinds.push_back({items[i].type, "", "", {}});
    kinds[it->second].items.push_back(static_cast<int32_t>(i));
  }
  for (CollapsedKind& k : kinds) {
    const size_t n = k.items.size();
    k.text = absl::StrCat(n, " ", k.type, n == 1 ? "" : "s");
    k.detail = CollapsedDetail(k.items, items, options);
  }
  return kinds;
}

}  // namespace

Overview BuildOverview(const ModelInfo& info, const Detection& detection,
                       const std::vector<ElementsOf>& symmetries,
                       const std::vector<ElementsOf>& groups, const OverviewOptions& options) {
  Overview o;
  o.options = options;
  o.lead = LeadOf(info, detection);
  o.items = ItemsOf(detection, o.lead, symmetries, groups);
  // The lead's elements, and those of every whole-part symmetry (drawn or
  // not, an item on them adds nothing).
  std::vector<SceneElement> lead_loci = o.lead.elements;
  for (int32_t m : o.lead.members)
    if (m < static_cast<int32_t>(symmetries.size()))
      for (const SceneElement& e : symmetries[m].elements) lead_loci.push_back(e);
  o.shown = Rank(options, info.diagonal, lead_loci, o.items);
  o.collapsed = Collapse(o.items, options);
  return o;
}

nlohmann::json OverviewJson(const Overview& o) {
  nlohmann::json lead_elements = nlohmann::json::array();
  for (const SceneElement& e : o.lead.elements) lead_elements.push_back(ElementJson(e));
  nlohmann::json items = nlohmann::json::array();
  for (const OverviewItem& it : o.items) {
    nlohmann::json elements = nlohmann::json::array();
    for (const SceneElement& e : it.elements) elements.push_back(ElementJson(e));
    items.push_back({{"key", it.key},
                     {"kind", it.kind == OverviewItem::Kind::kGroup ? "group" : "symmetry"},
                     {"index", it.index},
                     {"coverage", it.coverage},
                     {"type", it.type},
                     {"label", it.label},
                     {"title", it.title},
                     {"state", std::string(ItemStateName(it.state))},
                     {"rank", it.rank},
                     {"same_as", it.same_as},
                     {"source", it.source},
                     {"palette", it.palette},
                     {"faces", it.faces},
                     {"elements", elements}});
  }
  nlohmann::json collapsed = nlohmann::json::array();
  for (const CollapsedKind& k : o.collapsed)
    collapsed.push_back(
        {{"type", k.type}, {"text", k.text}, {"detail", k.detail}, {"items", k.items}});
  return {{"lead",
           {{"schoenflies", o.lead.schoenflies},
            {"words", o.lead.words},
            {"order", o.lead.order},
            {"generators", o.lead.generators},
            {"members", o.lead.members},
            {"coverage", o.lead.coverage},
            {"elements", lead_elements}}},
          {"items", items},
          {"shown", o.shown},
          {"collapsed", collapsed},
          {"options",
           {{"min_coverage", o.options.min_coverage},
            {"max_shown", o.options.max_shown},
            {"show_all", o.options.show_all}}}};
}

}  // namespace isodex::cli
