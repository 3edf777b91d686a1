// Writing a B-rep shape as a model file: STEP (AP214), IGES (5.3) or
// OpenCASCADE BREP, lengths in millimetres, so that BrepModel::Read
// (core/occt/brep_model.h) reads back the same size.
#ifndef ISODEX_EVAL_MODELS_MODEL_WRITER_H_
#define ISODEX_EVAL_MODELS_MODEL_WRITER_H_

#include <TopoDS_Shape.hxx>

#include <string>

#include "absl/status/status.h"
#include "core/model_info.h"

namespace isodex {

struct ModelWriteOptions {
  // IGES only. True (default): solids as IGES BRep entities (MSBO, type
  // 186), which keep the shared edges. False: each face as a trimmed
  // surface (type 144), as most CAD systems write IGES; the reader then
  // sews them again, within its tolerance.
  bool iges_brep = true;
};

// Writes `shape` (lengths in mm) to `path` in `format`, the file's unit set
// to millimetres; the extension of `path` is not looked at. Errors name the
// path: InvalidArgument when OpenCASCADE cannot translate the shape (or
// throws while doing so), Unavailable when the file cannot be written; no
// partial file is left behind. Sets OpenCASCADE's process-wide
// xstep.cascade.unit and write.step.unit to MM (as BrepModel::Read sets
// the first): not for concurrent use with other exchange code.
absl::Status WriteModelFile(const TopoDS_Shape& shape, ModelFormat format,
                            const std::string& path, const ModelWriteOptions& options = {});

}  // namespace isodex

#endif  // ISODEX_EVAL_MODELS_MODEL_WRITER_H_
