// Symmetry labels of a model file or a B-rep model: reads it
// (BrepModel::Read), samples its faces (SampleModel: a net of points ~h
// apart carrying their area, normal and curvatures) and labels the net
// (eval/symmetry_labels.h). The OpenCASCADE side of the labels, in its own
// target (isodex_eval_label_model) so the labelling itself stays pure.
#ifndef ISODEX_EVAL_LABEL_MODEL_H_
#define ISODEX_EVAL_LABEL_MODEL_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "core/occt/brep_model.h"
#include "eval/symmetry_labels.h"

namespace isodex {

struct LabelModelOptions {
  LabelOptions labels;
  // Net points over the whole surface (SamplingOptions::target_points).
  // Default 30,000, the detector's: h = sqrt(area / 30,000) resolves
  // features of a few percent of the part; labelling cost grows with it.
  int32_t target_points = 30000;
};

struct LabelModelStats {
  double read_ms = 0.0;
  double sample_ms = 0.0;
  double label_ms = 0.0;
  int32_t failed_faces = 0;  // faces the sampler skipped (their area is missing)
};

// What the labels are computed from: the model's description and its
// sample net (no OpenCASCADE type). With it, SymmetryCoverages
// (eval/symmetry_labels.h) measures other isometries by the labels' test.
struct LabelNet {
  ModelInfo info;
  SampleNet net;
};

// Samples an in-memory model as LabelModel does. The error of SampleModel
// when no face can be sampled.
absl::StatusOr<LabelNet> SampleForLabels(const BrepModel& model,
                                         const LabelModelOptions& options = {},
                                         LabelModelStats* stats = nullptr);

// Reads and samples a file (info.path is `path`). The errors of
// BrepModel::Read (NotFound, InvalidArgument naming the file) and of
// SampleForLabels.
absl::StatusOr<LabelNet> SampleFileForLabels(const std::string& path,
                                             const LabelModelOptions& options = {},
                                             LabelModelStats* stats = nullptr);

// Labels an in-memory model. The error of SampleModel when no face can be
// sampled.
absl::StatusOr<SymmetryLabels> LabelModel(const BrepModel& model,
                                          const LabelModelOptions& options = {},
                                          LabelModelStats* stats = nullptr);

// Reads and labels a file; labels.model is `path`. The errors of
// BrepModel::Read (NotFound, InvalidArgument naming the file) and of
// LabelModel.
absl::StatusOr<SymmetryLabels> LabelModelFile(const std::string& path,
                                              const LabelModelOptions& options = {},
                                              LabelModelStats* stats = nullptr);

}  // namespace isodex

#endif  // ISODEX_EVAL_LABEL_MODEL_H_
