// The over-split guard of spectral clustering (step 5 of
// core/spectral_clustering.h): adjacent parts merge unless a density valley
// separates them. Internal to core/.
#ifndef ISODEX_CORE_SPECTRAL_MERGE_H_
#define ISODEX_CORE_SPECTRAL_MERGE_H_

#include <utility>
#include <vector>

#include "core/spectral_graph.h"

namespace isodex {
namespace spectral {

// Per part: the (component, sibling) pairs of the confident spectral splits
// it descends from. Parts holding different siblings of one confident split
// never merge.
using Tags = std::vector<std::pair<int, int>>;

// Merges adjacent parts that no density valley separates (step 5 of the
// header). labels[i] is item i's part in [0, *n_parts) or -1 (not in any
// part). The boundary of parts a and b: the items with a mutual k-NN link
// into the other part (mutual, so that sparse items, whose neighbour lists
// reach far, do not crowd the boundary and fake a valley). Each round merges
// the qualifying pairs in order of decreasing valley ratio, each part at most
// once, until no pair qualifies. Compacts labels, tags and *n_parts.
void MergePartsWithoutValley(const Context& ctx, std::vector<int>* labels,
                             int* n_parts, std::vector<Tags>* tags);

}  // namespace spectral
}  // namespace isodex

#endif  // ISODEX_CORE_SPECTRAL_MERGE_H_
