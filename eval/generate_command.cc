// isodex generate: writes the project's own models with known geometry (used
// by the demo; the ground-truth evaluation families grow here).
#include <BRepTools.hxx>
#include <TopoDS_Shape.hxx>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/status_macros.h"
#include "eval/models/mechanical_parts.h"
#include "eval/models/model_copies.h"
#include "eval/models/model_writer.h"
#include "eval/models/part_families.h"
#include "eval/models/shapes.h"
#include "eval/models/truth_scenes.h"
#include "indexer/model_files.h"
#include "tools/args.h"
#include "eval/commands.h"
#include "tools/command_status.h"
#include "tools/commands.h"
#include "tools/output.h"

namespace isodex::cli {
namespace {

struct NamedShape {
  std::string name;
  std::string what;
  TopoDS_Shape shape;
  bool step = false;  // written as NAME.step instead of NAME.brep
};

std::vector<NamedShape> DemoModels() {
  std::vector<NamedShape> out;
  out.push_back({"plate-with-hole", "60 x 40 x 5 mm plate with a 16 mm through hole",
                 shapes::PlateWithHole(60, 40, 5, 8)});
  const TopoDS_Shape patch = shapes::FreeFormPatch(40, 30, 8, 7);
  out.push_back({"freeform-mirror-pair", "a free-form patch and its mirror image in x = 50",
                 shapes::Compound({patch, shapes::Transformed(patch, RigidTransform::Mirror(Vec3::UnitX(), 50))})});
  std::vector<TopoDS_Shape> ring;
  const TopoDS_Shape moved =
      shapes::Transformed(patch, RigidTransform{Mat3::Identity(), Vec3(30, -15, 0)});
  for (int k = 0; k < 4; ++k) ring.push_back(shapes::Transformed(moved, RigidTransform::Rotation(Vec3::UnitZ(), k * M_PI / 2)));
  out.push_back({"freeform-c4", "four copies of a free-form patch rotated by 90 degrees about z",
                 shapes::Compound(ring)});
  out.push_back({"torus", "torus R = 20, r = 6 (analytic)", shapes::TorusFace(20, 6)});
  return out;
}

Args GenerateArgs() {
  Args args("isodex generate",
            "isodex generate OUT_DIR [--family demo|truth|similar|mechanical]\n"
            "       isodex generate OUT_DIR --family copies --from PATH",
            "Writes models with known geometry as .brep files into OUT_DIR\n"
            "(created if missing), one line per model on stdout.");
  args.Positional("OUT_DIR", "directory to write the models into");
  args.Option("family", "NAME",
              "which models: demo (a few models), truth (the evaluation scenes, each with\n"
              "                          NAME.truth.json giving its true symmetries), similar\n"
              "                          (the similarity families: base parts, moved and mirror\n"
              "                          copies, edited variants, containing parts, distractors;\n"
              "                          relations in similar.truth.json), mechanical (plates,\n"
              "                          flanges, gears, L-brackets, filleted boxes, hex nuts,\n"
              "                          extrusions, revolution parts, negatives, each with\n"
              "                          NAME.truth.json giving its true point group), copies\n"
              "                          (of the real models under --from: each moved, mirrored\n"
              "                          and re-exported through the other format, with\n"
              "                          NAME.copies.json giving the true transforms)",
              "demo");
  args.Option("from", "PATH",
              "--family copies: a model file, or a directory walked for model files");
  args.Flag("with-large", "--family mechanical: also the ~500-face pocket plate");
  args.Option("seed", "S", "seed of the truth scenes and of the mechanical parts' poses", "1");
  return args;
}

// The models of a family, the truth file of each (when it has one), and
// the relations of the whole family set (--family similar).
struct Family {
  std::vector<NamedShape> models;
  std::vector<std::string> truths;
  std::string similar_truth;
};

absl::StatusOr<Family> MechanicalFamily(uint64_t seed, bool include_large) {
  MechanicalOptions options;
  options.seed = seed;
  options.include_large = include_large;
  Family f;
  for (const MechanicalPart& p : MakeMechanicalParts(options)) {
    if (p.shape.IsNull())
      return absl::InternalError(
          absl::StrCat(p.name, ": OpenCASCADE could not build the part"));
    f.models.push_back(
        {p.name, absl::StrCat(p.family, ", ", p.truth.schoenflies, ": ", p.description), p.shape});
    f.truths.push_back(MechanicalTruthJson(p));
  }
  return f;
}

Family SimilarFamily(int64_t seed) {
  FamilyOptions options;
  options.seed = static_cast<uint64_t>(seed);
  Family f;
  nlohmann::json parts = nlohmann::json::array();
  for (FamilyPart& p : MakePartFamilies(options)) {
    const std::string relation = FamilyRelationName(p.relation);
    f.models.push_back(
        {p.name, p.base.empty() ? relation : absl::StrCat(relation, " of ", p.base), p.shape});
    nlohmann::json m = nlohmann::json::array();
    for (int r = 0; r < 3; ++r)
      m.push_back({p.transform.rotation(r, 0), p.transform.rotation(r, 1),
                   p.transform.rotation(r, 2), p.transform.translation(r)});
    parts.push_back({{"part_id", p.name}, {"base", p.base}, {"relation", relation},
                     {"matrix", m}});
  }
  f.similar_truth = nlohmann::json{{"schema", "isodex.similar-truth/1"},
                                   {"seed", seed},
                                   {"parts", parts}}.dump(1) + "\n";
  return f;
}

Family TruthFamily(uint64_t seed) {
  SceneOptions options;
  options.seed = seed;
  Family f;
  for (const TruthScene& scene : MakeTruthScenes(options)) {
    f.models.push_back({scene.name,
                        absl::StrCat(scene.family, scene.approximate ? " (approximate)" : "",
                                     scene.step ? " (STEP)" : "", ", ",
                                     scene.symmetries.size(), " true symmetries"),
                        scene.shape, scene.step});
    f.truths.push_back(TruthJson(scene));
  }
  return f;
}

// Writes the models and truth files into `dir`, a line per file on stdout.
absl::Status WriteFamily(const Family& f, const std::filesystem::path& dir) {
  for (size_t i = 0; i < f.models.size(); ++i) {
    const NamedShape& m = f.models[i];
    const std::string path = (dir / (m.name + (m.step ? ".step" : ".brep"))).string();
    if (m.step) {
      ISODEX_RETURN_IF_ERROR(WriteModelFile(m.shape, ModelFormat::kStep, path));
    } else if (!BRepTools::Write(m.shape, path.c_str())) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": cannot write"));
    }
    if (i < f.truths.size())
      ISODEX_RETURN_IF_ERROR(WriteText((dir / (m.name + ".truth.json")).string(), f.truths[i]));
    std::cout << path << "  " << m.what << "\n";
  }
  if (!f.similar_truth.empty()) {
    const std::string truth = (dir / "similar.truth.json").string();
    ISODEX_RETURN_IF_ERROR(WriteText(truth, f.similar_truth));
    std::cout << truth << "  relations of the parts to their base parts\n";
  }
  return absl::OkStatus();
}

// --family copies: three copies of every model under `from`, one line each.
absl::Status WriteCopies(const std::string& from, const std::string& dir, uint64_t seed) {
  ISODEX_ASSIGN_OR_RETURN(const std::vector<ModelJob> jobs,
                          FindModelFiles({from}, PartIdMode::kRelativePathWithExtension));
  std::vector<std::string> models;
  for (const ModelJob& j : jobs) {
    models.push_back(j.path);
    for (const std::string& p : j.also_given_by) models.push_back(p);
  }
  CopyOptions options;
  options.seed = seed;
  ISODEX_ASSIGN_OR_RETURN(const std::vector<CopyOutcome> outcomes,
                          WriteModelCopies(models, dir, options));
  int failed = 0;
  for (const CopyOutcome& o : outcomes) {
    if (o.status.ok()) {
      std::cout << absl::StrFormat("%s: %zu copies (%.1f s)\n", o.truth_path,
                                   o.truth.copies.size(), o.seconds);
    } else {
      ++failed;
      std::cerr << "isodex generate: " << o.status.message() << "\n";
    }
  }
  std::cout << absl::StrFormat("%zu models, %d failed\n", outcomes.size(), failed);
  if (!outcomes.empty() && failed == static_cast<int>(outcomes.size()))
    return ShownFailure();
  return absl::OkStatus();
}

}  // namespace

absl::Status RunGenerate(int argc, char** argv) {
  Args args = GenerateArgs();
  if (std::optional<absl::Status> done = ParseOrHelp(args, argc, argv)) return *done;
  if (args.positional().size() != 1) return UsageError("expects exactly one OUT_DIR argument");
  const std::string family = args.GetOr("family", "demo");
  if (family != "demo" && family != "truth" && family != "similar" && family != "mechanical" &&
      family != "copies")
    return UsageError(absl::StrCat("unknown --family '", family,
                                   "' (known: demo, truth, similar, mechanical, copies)"));
  if ((family == "copies") != args.Has("from"))
    return UsageError("--from PATH goes with --family copies, and --family copies needs it");
  absl::StatusOr<int64_t> seed = args.GetInt("seed", 1, 0, INT64_MAX);
  if (!seed.ok()) return AsUsageError(seed.status());
  const std::filesystem::path dir = args.positional()[0];
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    return absl::InvalidArgumentError(absl::StrCat(dir.string(), ": cannot create directory"));
  if (family == "copies")
    return WriteCopies(*args.Get("from"), dir.string(), static_cast<uint64_t>(*seed));
  Family models;
  if (family == "demo") {
    models.models = DemoModels();
  } else if (family == "mechanical") {
    ISODEX_ASSIGN_OR_RETURN(models,
                            MechanicalFamily(static_cast<uint64_t>(*seed), args.Has("with-large")));
  } else if (family == "similar") {
    models = SimilarFamily(*seed);
  } else {
    models = TruthFamily(static_cast<uint64_t>(*seed));
  }
  return WriteFamily(models, dir);
}

}  // namespace isodex::cli
