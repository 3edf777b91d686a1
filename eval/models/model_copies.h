// Truth on real parts by construction (issue 14, item 2a): three copies of
// a real model file, each an isometry of the original whose matrix is
// known, written beside a truth file (eval/models/copies_truth.h):
//   <stem>.moved<ext>      a random rigid motion (rotation uniform over
//                          SO(3) about the part's box centre, translation
//                          of the order of its diagonal), same format;
//   <stem>.mirrored<ext>   the mirror image in a random plane through the
//                          part, then a random rigid motion (det -1), same
//                          format, faces oriented outward;
//   <stem>.reexport<ext'>  the identity, through the other exchange format:
//                          STEP -> IGES, IGES -> STEP, BREP -> STEP;
//   <stem>.copies.json     the truth.
// <stem> is the original's file name without its extension, <ext> the
// canonical extension of its format (.step, .iges, .brep). Every copy is
// read back with BrepModel::Read and checked against the original mapped
// by its matrix before the truth is written (see CheckCopy).
#ifndef ISODEX_EVAL_MODELS_MODEL_COPIES_H_
#define ISODEX_EVAL_MODELS_MODEL_COPIES_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/isometry.h"
#include "core/occt/brep_model.h"
#include "eval/models/copies_truth.h"

namespace isodex {

struct CopyOptions {
  // Seed of the batch. Each model's own seed mixes it with the model's
  // file name, so a model's copies do not depend on the other models of the
  // batch or their order. Default 1.
  uint64_t seed = 1;
  // Length of the translations, in diagonals of the part: uniform in
  // [0.5, 1.5] x translation_scale. Default 1.
  double translation_scale = 1.0;
  // Read-back tolerances (CheckCopy). Area and the volume of closed shells:
  // relative, default 0.1 %. Bounding box and vertex positions: fractions
  // of the original's diagonal, default 0.1 %.
  double area_tolerance = 1e-3;
  double length_tolerance = 1e-3;
  // IGES copies as IGES BRep entities (true, default) or as trimmed
  // surfaces (false); see ModelWriteOptions.
  bool iges_brep = true;
  // Write the re-exported copy (true, default); false: the moved and
  // mirrored copies only (a vault of motions, scripts/bench-vault).
  bool reexport = true;
};

// The model's own seed (see CopyOptions::seed): a hash of the batch seed
// and the file name of `model` (not its directory).
uint64_t ModelSeed(uint64_t batch_seed, const std::string& model);

// The two isometries of a model's copies, deterministic in `seed`:
// `moved` direct, `mirrored` indirect (a mirror in a plane through the box
// about `center`, then a motion). Rotations are uniform about `center`;
// translations have lengths uniform in [0.5, 1.5] x scale x diagonal.
struct CopyMotions {
  RigidTransform moved;
  RigidTransform mirrored;
};
CopyMotions RandomCopyMotions(uint64_t seed, const Vec3& center, double diagonal,
                              double scale = 1.0);

// The other exchange format of a copy re-exported from `format`:
// STEP -> IGES, IGES -> STEP, BREP -> STEP.
ModelFormat ReexportFormat(ModelFormat format);

// Checks that `copy` is `original` mapped by `t` (original -> copy): same
// face count; area and volume of closed shells (so a mirrored solid whose
// faces point inward fails) within options.area_tolerance; the copy's
// bounding box, mapped back by t^-1, the original's within
// options.length_tolerance x diagonal; and every vertex of the original,
// mapped by t, within the same distance of a vertex of the copy.
// InvalidArgument naming copy's path and the first check that fails;
// otherwise the measured errors.
absl::StatusOr<CopyCheck> CheckCopy(const BrepModel& original, const BrepModel& copy,
                                    const RigidTransform& t, const CopyOptions& options = {});

// Reads `model`, writes its three copies and their truth into `out_dir`
// (which must exist), reading back and checking each copy. Returns the
// truth as written to <stem>.copies.json. Errors, each naming the file and
// the reason: the original cannot be read (BrepModel::Read's errors);
// OpenCASCADE cannot write a copy (InvalidArgument) or the file cannot be
// written (Unavailable); a copy does not read back or fails CheckCopy
// (InvalidArgument). On error, no truth file is written and the copies
// already written are removed.
absl::StatusOr<CopiesTruth> WriteCopiesOfModel(const std::string& model,
                                               const std::string& out_dir,
                                               const CopyOptions& options = {});

// One model of a batch.
struct CopyOutcome {
  std::string model;       // as given
  absl::Status status;     // WriteCopiesOfModel's
  std::string truth_path;  // <out_dir>/<stem>.copies.json; empty on error
  CopiesTruth truth;       // empty on error
  double seconds = 0.0;    // wall time, reading and checks included
};

// WriteCopiesOfModel for each model in turn, into `out_dir` (created if
// missing). A model that fails is reported in its outcome and the batch
// goes on; so is a model whose stem is that of an earlier model of the
// batch (InvalidArgument: its outputs would overwrite the earlier ones).
// Fails only when `out_dir` cannot be created (Unavailable).
absl::StatusOr<std::vector<CopyOutcome>> WriteModelCopies(const std::vector<std::string>& models,
                                                          const std::string& out_dir,
                                                          const CopyOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_EVAL_MODELS_MODEL_COPIES_H_
