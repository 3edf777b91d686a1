// The ranges of what a PartRecord holds, checked before anything indexes
// or sizes with it: a record read back from the store (a damaged or edited
// database), decoded from a worker's message, or about to be stored. The
// descriptors, the nets rebuilt from signatures, the reports and the
// pictures index arrays with surface types and face numbers; this is the
// one place that makes sure they can. Pure code, no I/O.
#ifndef ISODEX_STORAGE_RECORD_CHECKS_H_
#define ISODEX_STORAGE_RECORD_CHECKS_H_

#include "absl/status/status.h"
#include "storage/part_record.h"

namespace isodex {

// OK, or DataLoss naming the part and the first value out of range:
//  - model: a format or surface type outside its enum; faces[i].index
//    other than i; a face area, the unit factor or the area that is not
//    finite and >= 0 (the unit factor > 0); an adjacency pair naming a
//    face out of range or one face twice;
//  - signatures: faces not strictly increasing within the faces; a
//    position, normal, tangent or curvature that is not finite;
//  - descriptors: a value that is not finite; per-face descriptors not one
//    per face, or of unequal or zero size;
//  - detection: a class or group type outside its enum; a negative count
//    (votes, noise, cluster size, points, support, order, net points); a
//    symmetry whose id is not its position; a cluster, a group member or
//    a patch or group face that names a symmetry or face out of range.
absl::Status CheckRecordRanges(const PartRecord& record);

}  // namespace isodex

#endif  // ISODEX_STORAGE_RECORD_CHECKS_H_
