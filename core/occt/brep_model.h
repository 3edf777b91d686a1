// Reading STEP, IGES and OpenCASCADE .brep files into a B-rep model: the
// OpenCASCADE shape plus its plain description (core/model_info.h).
// This folder owns every OpenCASCADE type of the project.
#ifndef ISODEX_CORE_OCCT_BREP_MODEL_H_
#define ISODEX_CORE_OCCT_BREP_MODEL_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "core/model_info.h"

class TopoDS_Shape;
class TopoDS_Face;

namespace isodex {

class BrepModel {
 public:
  // Reads a model file. The format comes from the extension (.step/.stp,
  // .iges/.igs, .brep/.brp) and is checked against the content; a file with
  // another extension is recognised by its content. Lengths are converted to
  // millimetres. Errors (InvalidArgument or NotFound), each naming the file:
  // missing file, a directory, empty file, unknown format, content that is
  // not the format its extension claims, unreadable or truncated content, no
  // faces. OpenCASCADE exceptions and signals raised while reading are
  // caught and reported as errors.
  static absl::StatusOr<BrepModel> Read(const std::string& path);

  // Wraps a shape built in memory (generators, tests). Fails when it has no
  // faces. `name` is stored as the path.
  static absl::StatusOr<BrepModel> FromShape(const TopoDS_Shape& shape,
                                             const std::string& name);

  const ModelInfo& info() const;
  const TopoDS_Shape& shape() const;
  // Face `index` (0-based, TopExp::MapShapes order) with its orientation.
  const TopoDS_Face& face(int index) const;
  int face_count() const;

 private:
  struct Data;
  explicit BrepModel(std::shared_ptr<const Data> data);
  std::shared_ptr<const Data> data_;
};

}  // namespace isodex

#endif  // ISODEX_CORE_OCCT_BREP_MODEL_H_
