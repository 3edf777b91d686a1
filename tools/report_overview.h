// What the overview of a picture leads with (isodex report, render): the
// whole part's point group (Schoenflies and in words) with its generators
// drawn, then the few symmetries and groups that cover most of the part,
// ranked by coverage; everything else collapsed by type in the side table,
// drawn on demand. Plain values computed from a Detection and the element
// geometry of its symmetries and groups.
#ifndef ISODEX_TOOLS_REPORT_OVERVIEW_H_
#define ISODEX_TOOLS_REPORT_OVERVIEW_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "core/detection.h"
#include "core/model_info.h"
#include "tools/scene_elements.h"

namespace isodex::cli {

struct OverviewOptions {
  // An item (a group, or a symmetry in no group) is drawn when it covers
  // at least this fraction of the part's area. Default 0.10: on real parts
  // the many groups of a few tiny faces (pins, fillets, chamfers) stay in
  // the side table.
  double min_coverage = 0.10;
  // At most this many items are drawn, by decreasing coverage (the lead
  // comes on top). Default 8: the palette has nine hues, one for the lead.
  int32_t max_shown = 8;
  // Draw every item (the old overview); the ranking is kept.
  bool show_all = false;
};

// The whole part's point group (core/part_symmetry.h) and what draws it.
struct LeadVisual {
  std::string schoenflies = "C_1";  // as PartSymmetry::schoenflies
  std::string words;                // "one mirror plane"
  int32_t order = 1;
  std::vector<int32_t> generators;  // symmetry ids
  // Every symmetry of the whole part (IsWholePartSymmetry), generators
  // included, by id.
  std::vector<int32_t> members;
  double coverage = 1.0;
  // The principal axis (order != 1) and the generators' planes and other
  // axes, each labelled ("C2", "mirror").
  std::vector<SceneElement> elements;
};

// Why an item is or is not drawn. Persistent in the report JSON as
// ItemStateName.
enum class ItemState {
  kShown,        // drawn, with its rank
  kInLead,       // a symmetry of the whole part, or a group of such only
  kSameElement,  // its element is one already drawn (the lead's or a shown item's)
  kSameSource,   // a group whose largest member gives a shown item its coverage
  kSmall,        // covers less than OverviewOptions::min_coverage
  kBeyondLimit,  // past OverviewOptions::max_shown
};
// "shown", "in_lead", "same_element", "same_source", "small",
// "beyond_limit".
std::string_view ItemStateName(ItemState s);

struct OverviewItem {
  enum class Kind { kSymmetry, kGroup };
  Kind kind = Kind::kSymmetry;
  int32_t index = 0;        // symmetry id or group index
  std::string key;          // "s12" or "g3"
  double coverage = 0.0;    // area fraction it stands for (see BuildOverview)
  std::string type;         // collapsing key, singular: "reflection", "extrusion group"
  std::string label;        // drawn beside its element: "x3", "C4", "mirror"
  std::string title;        // "linear pattern x3, step 1.27 mm"
  ItemState state = ItemState::kSmall;
  int32_t rank = 0;         // 1.. when shown, else 0
  int32_t same_as = -1;     // kSameElement, kSameSource: the shown item's index in items; -1: the lead's
  int32_t source = -1;      // the symmetry whose coverage it takes (-1: its own faces')
  int32_t palette = 0;      // colour index (0 is the lead's)
  std::vector<int32_t> faces;  // the faces it colours (groups: members' patches and own faces)
  std::vector<SceneElement> elements;
};

// The items not drawn, of one type: "9 extrusion groups", "each under 10%
// of the area".
struct CollapsedKind {
  std::string type;
  std::string text;
  std::string detail;
  std::vector<int32_t> items;  // indices in Overview::items
};

struct Overview {
  LeadVisual lead;
  std::vector<OverviewItem> items;  // ranked: by decreasing coverage (groups first on ties)
  std::vector<int32_t> shown;       // indices in items, by rank
  std::vector<CollapsedKind> collapsed;
  OverviewOptions options;
};

// "one mirror plane" for "C_s", ... ; the Schoenflies name itself for an
// unknown one.
std::string PointGroupWords(const std::string& schoenflies);

// What the scene draws of one symmetry or group: its label ("rotation C4
// (90°)", "linear pattern x3") and elements.
struct ElementsOf {
  std::string label;
  std::vector<SceneElement> elements;
};

// The overview of `detection` on the part `info`. `symmetries[id]` and
// `groups[index]` are what the scene draws of each symmetry and group. Items: every group, and every symmetry in no
// group. A symmetry's coverage is its own; a group's is the largest of its
// members that are not whole-part symmetries, or its faces' (continuous
// groups). Items with coverage >= min_coverage whose first element is not
// one already drawn (SameElement within 2% of the diagonal and 2 degrees)
// and whose coverage does not come from the symmetry of a shown item are
// shown, at most max_shown.
Overview BuildOverview(const ModelInfo& info, const Detection& detection,
                       const std::vector<ElementsOf>& symmetries,
                       const std::vector<ElementsOf>& groups,
                       const OverviewOptions& options = {});

// {"lead": {...}, "items": [...], "shown": [...], "collapsed": [...],
//  "options": {...}}; items name their state with ItemStateName.
nlohmann::json OverviewJson(const Overview& overview);

}  // namespace isodex::cli

#endif  // ISODEX_TOOLS_REPORT_OVERVIEW_H_
