// Pose-invariant descriptors of a part and of its faces, for ranking
// candidate parts of inter-model similarity (method.md section 9) by
// nearest neighbours before any geometry is compared. Pure computation
// over the sample net and the model's description.
//
// Every point stands for the area of its face divided by the face's point
// count (not its own sampled area), so that the descriptors computed from
// the net at indexing time and from the stored signatures (which keep no
// point areas) are the same.
#ifndef ISODEX_CORE_DESCRIPTORS_H_
#define ISODEX_CORE_DESCRIPTORS_H_

#include <vector>

#include "core/model_info.h"
#include "core/sample_net.h"

namespace isodex {

// Layout of the global descriptor (kGlobalDescriptorDims floats):
//   [0, 9)   area fractions by shape index s = (2/pi) atan((k1+k2)/(k1-k2))
//            in 8 bins over [-1, 1], plus one bin for flat points
//            (|k1|, |k2| <= kFlatCurvature)
//   [9, 15)  area fractions by curvedness sqrt((k1^2+k2^2)/2) in 6 bins of
//            log10 over [-3, 0] (1/mm; the flat points fall in none)
//   [15, 26) area fractions by surface type (SurfaceType order)
//   26       0.5 ln(total area, mm^2)
//   [27, 30) 0.5 ln of the square roots of the eigenvalues of the
//            area-weighted covariance of the points (largest first; mm)
//   30       0.5 ln(1 + face count)
// Fractions are in [0, 1]; the log terms make a 10% change of size a
// distance of about 0.05. Everything is invariant under rigid motions and
// mirrors (curvatures are taken against outward normals).
inline constexpr int kGlobalDescriptorDims = 31;
// Layout of a face descriptor (kFaceDescriptorDims floats):
//   [0, 11)  0.5 one-hot surface type
//   11       0.5 ln(face area, mm^2)
//   [12, 15) 0.5 ln of the principal extents of the face's points (as above)
//   [15, 17) 0.3 asinh(50 k) of the area-weighted mean k1 and k2 (1/mm)
//   [17, 22) area fractions by shape index in 4 bins, plus flat
// A face without points gets its type and area and zeros elsewhere.
inline constexpr int kFaceDescriptorDims = 22;
// Curvatures at or below this (1/mm) count as flat: radii above 1 m.
inline constexpr double kFlatCurvature = 1e-3;

struct Descriptors {
  std::vector<float> global;                 // kGlobalDescriptorDims
  std::vector<std::vector<float>> per_face;  // one per info.faces entry
};

// The descriptors of a part whose net is `net` (point faces index
// info.faces). A net without points gives the type fractions and size
// terms from `info` alone.
Descriptors ComputeDescriptors(const SampleNet& net, const ModelInfo& info);

}  // namespace isodex

#endif  // ISODEX_CORE_DESCRIPTORS_H_
