#include "eval/models/model_writer.h"

#include <BRepTools.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <IGESControl_Writer.hxx>
#include <Interface_Static.hxx>
#include <STEPControl_Writer.hxx>
#include <Standard_ErrorHandler.hxx>
#include <Standard_Failure.hxx>

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

absl::Status NotTranslated(const std::string& path, std::string_view why) {
  return absl::InvalidArgumentError(absl::StrCat(path, ": OpenCASCADE cannot write the shape (",
                                                 Sv(why), ")"));
}

absl::Status NotWritten(const std::string& path) {
  return absl::UnavailableError(absl::StrCat(path, ": cannot write the file"));
}

absl::Status WriteStep(const TopoDS_Shape& shape, const std::string& path) {
  // The shape's lengths are mm; so are the file's.
  Interface_Static::SetCVal("xstep.cascade.unit", "MM");
  Interface_Static::SetCVal("write.step.unit", "MM");
  STEPControl_Writer writer;
  if (writer.Transfer(shape, STEPControl_AsIs) != IFSelect_RetDone)
    return NotTranslated(path, "the STEP translation failed");
  if (writer.Write(path.c_str()) != IFSelect_RetDone) return NotWritten(path);
  return absl::OkStatus();
}

absl::Status WriteIges(const TopoDS_Shape& shape, const std::string& path, bool brep) {
  Interface_Static::SetCVal("xstep.cascade.unit", "MM");
  IGESControl_Writer writer("MM", brep ? 1 : 0);
  if (!writer.AddShape(shape)) return NotTranslated(path, "the IGES translation failed");
  writer.ComputeModel();
  if (!writer.Write(path.c_str())) return NotWritten(path);
  return absl::OkStatus();
}

}  // namespace

absl::Status WriteModelFile(const TopoDS_Shape& shape, ModelFormat format,
                            const std::string& path, const ModelWriteOptions& options) {
  if (shape.IsNull()) return NotTranslated(path, "the shape is null");
  absl::Status status;
  try {
    OCC_CATCH_SIGNALS
    switch (format) {
      case ModelFormat::kStep: status = WriteStep(shape, path); break;
      case ModelFormat::kIges: status = WriteIges(shape, path, options.iges_brep); break;
      case ModelFormat::kBrep:
        status = BRepTools::Write(shape, path.c_str()) ? absl::OkStatus() : NotWritten(path);
        break;
    }
  } catch (const Standard_Failure& e) {
    status = NotTranslated(path, absl::StrCat("exception: ", e.GetMessageString()));
  }
  // A failed writer may leave a partial file behind: remove it.
  if (!status.ok()) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
  }
  return status;
}

}  // namespace isodex
