#include "tools/gltf_export.h"

#include <cmath>
#include <cstring>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/status_macros.h"
#include "tools/detection_json.h"

namespace isodex::cli {
namespace {

constexpr uint32_t kMagic = 0x46546C67;      // "glTF"
constexpr uint32_t kChunkJson = 0x4E4F534A;  // "JSON"
constexpr uint32_t kChunkBin = 0x004E4942;   // "BIN\0"
constexpr int kFloat = 5126, kUnsignedInt = 5125;
constexpr int kArrayBuffer = 34962, kElementArrayBuffer = 34963;

void PutU32(std::string& out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
void PutF32(std::string& out, float f) {
  uint32_t v;
  std::memcpy(&v, &f, 4);
  PutU32(out, v);
}
uint32_t GetU32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= static_cast<uint32_t>(static_cast<unsigned char>(s[at + k])) << (8 * k);
  return v;
}

double SrgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}
double LinearToSrgb(double c) {
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

absl::Status Invalid(const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat("invalid glTF: ", what));
}

int ComponentCount(const std::string& type) {
  if (type == "SCALAR") return 1;
  if (type == "VEC2") return 2;
  if (type == "VEC3") return 3;
  if (type == "VEC4") return 4;
  if (type == "MAT4") return 16;
  return 0;
}
int ComponentSize(int component) {
  switch (component) {
    case 5120: case 5121: return 1;
    case 5122: case 5123: return 2;
    case 5125: case 5126: return 4;
    default: return 0;
  }
}

// The mesh part of a glTF being written: BIN layout all positions, then
// all normals, then all indices; one primitive per face, one material per
// colour.
struct GlbMesh {
  std::string positions, normals, indices;
  nlohmann::json accessors = nlohmann::json::array();
  nlohmann::json primitives = nlohmann::json::array();
  nlohmann::json materials = nlohmann::json::array();
  std::map<std::string, int> material_of;  // by colour
};

// The material of `color`, added on its first use.
int MaterialOf(const Rgb& color, GlbMesh& m) {
  auto [it, added] = m.material_of.emplace(color.Hex(), static_cast<int>(m.materials.size()));
  if (added)
    m.materials.push_back(
        {{"name", absl::StrCat("isodex ", color.Hex())},
         {"doubleSided", true},
         {"pbrMetallicRoughness",
          {{"baseColorFactor",
            {SrgbToLinear(color.r / 255.0), SrgbToLinear(color.g / 255.0),
             SrgbToLinear(color.b / 255.0), 1.0}},
           {"metallicFactor", 0.0},
           {"roughnessFactor", 0.7}}}});
  return it->second;
}

void AddFace(const FaceMesh& f, const Rgb& color, GlbMesh& m) {
  const int material = MaterialOf(color, m);
  Eigen::Vector3f lo = f.positions[0], hi = f.positions[0];
  for (const Eigen::Vector3f& p : f.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const int first = static_cast<int>(m.accessors.size());
  m.accessors.push_back({{"bufferView", 0}, {"byteOffset", m.positions.size()},
                         {"componentType", kFloat}, {"count", f.positions.size()},
                         {"type", "VEC3"}, {"min", {lo.x(), lo.y(), lo.z()}},
                         {"max", {hi.x(), hi.y(), hi.z()}}});
  m.accessors.push_back({{"bufferView", 1}, {"byteOffset", m.normals.size()},
                         {"componentType", kFloat}, {"count", f.normals.size()},
                         {"type", "VEC3"}});
  m.accessors.push_back({{"bufferView", 2}, {"byteOffset", m.indices.size()},
                         {"componentType", kUnsignedInt}, {"count", 3 * f.triangles.size()},
                         {"type", "SCALAR"}});
  for (const Eigen::Vector3f& p : f.positions)
    for (int k = 0; k < 3; ++k) PutF32(m.positions, p[k]);
  for (const Eigen::Vector3f& n : f.normals)
    for (int k = 0; k < 3; ++k) PutF32(m.normals, n[k]);
  for (const auto& t : f.triangles)
    for (uint32_t v : t) PutU32(m.indices, v);
  m.primitives.push_back({{"attributes", {{"POSITION", first}, {"NORMAL", first + 1}}},
                          {"indices", first + 2},
                          {"material", material},
                          {"mode", 4},
                          {"extras", {{"face", f.face}}}});
}

// The glTF JSON of `mesh`, with the detection in scenes[0].extras.isodex.
nlohmann::json GltfJson(const ModelInfo& info, const Detection& detection,
                        const ReportScene& scene, const GlbMesh& mesh, size_t bin_size) {
  const size_t np = mesh.positions.size(), nn = mesh.normals.size();
  nlohmann::json views = {
      {{"buffer", 0}, {"byteOffset", 0}, {"byteLength", np}, {"byteStride", 12},
       {"target", kArrayBuffer}},
      {{"buffer", 0}, {"byteOffset", np}, {"byteLength", nn}, {"byteStride", 12},
       {"target", kArrayBuffer}},
      {{"buffer", 0}, {"byteOffset", np + nn}, {"byteLength", mesh.indices.size()},
       {"target", kElementArrayBuffer}}};
  nlohmann::json face_colors = nlohmann::json::array();
  for (const Rgb& c : scene.face_colors) face_colors.push_back(c.Hex());
  nlohmann::json isodex = {
      {"schema", "isodex.gltf/1"},
      {"units", "positions in mm, model frame (Z up); the root node scales to m and turns Z up "
                "into Y up"},
      {"face_colors", face_colors},
      {"face_symmetry", scene.face_symmetry},
      {"detection", DetectionJson(info, detection, /*with_timings=*/true)}};
  const std::string name = info.path.empty() ? std::string("model") : info.path;
  // Column-major: x -> x, y -> -z, z -> y, scaled mm -> m.
  const double s = 0.001;
  return {
      {"asset", {{"version", "2.0"}, {"generator", "isodex export"}}},
      {"scene", 0},
      {"scenes", {{{"name", name}, {"nodes", {0}}, {"extras", {{"isodex", isodex}}}}}},
      {"nodes",
       {{{"name", name},
         {"mesh", 0},
         {"matrix", {s, 0, 0, 0, 0, 0, -s, 0, 0, s, 0, 0, 0, 0, 0, 1}}}}},
      {"meshes", {{{"name", name}, {"primitives", mesh.primitives}}}},
      {"materials", mesh.materials},
      {"accessors", mesh.accessors},
      {"bufferViews", views},
      {"buffers", {{{"byteLength", bin_size}}}}};
}

// The .glb container: header, JSON chunk, BIN chunk, each padded to 4 bytes.
std::string PackGlb(std::string json, std::string bin) {
  while (json.size() % 4) json.push_back(' ');
  while (bin.size() % 4) bin.push_back('\0');
  std::string out;
  out.reserve(12 + 8 + json.size() + 8 + bin.size());
  PutU32(out, kMagic);
  PutU32(out, 2);
  PutU32(out, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  PutU32(out, static_cast<uint32_t>(json.size()));
  PutU32(out, kChunkJson);
  out += json;
  PutU32(out, static_cast<uint32_t>(bin.size()));
  PutU32(out, kChunkBin);
  out += bin;
  return out;
}

}  // namespace

std::string WriteGlb(const ModelInfo& info, const Detection& detection, const ModelMesh& mesh,
                     const ReportScene& scene) {
  GlbMesh m;
  for (const FaceMesh& f : mesh.faces) {
    if (f.triangles.empty()) continue;
    const Rgb color = f.face >= 0 && f.face < static_cast<int32_t>(scene.face_colors.size())
                          ? scene.face_colors[f.face]
                          : kNeutralColor;
    AddFace(f, color, m);
  }
  std::string bin = m.positions + m.normals + m.indices;  // each a multiple of 4 bytes
  const nlohmann::json gltf = GltfJson(info, detection, scene, m, bin.size());
  return PackGlb(gltf.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                 std::move(bin));
}

namespace {

// The two chunks of a .glb.
struct GlbChunks {
  nlohmann::json gltf;
  std::string bin;
};

absl::StatusOr<GlbChunks> ReadChunks(const std::string& bytes) {
  if (bytes.size() < 20) return Invalid("shorter than a header and one chunk");
  if (GetU32(bytes, 0) != kMagic) return Invalid("bad magic (not a binary glTF)");
  if (GetU32(bytes, 4) != 2) return Invalid(absl::StrCat("version ", GetU32(bytes, 4), ", not 2"));
  if (GetU32(bytes, 8) != bytes.size())
    return Invalid(absl::StrCat("header length ", GetU32(bytes, 8), " but the file has ",
                                bytes.size(), " bytes"));
  const uint32_t json_length = GetU32(bytes, 12);
  if (GetU32(bytes, 16) != kChunkJson) return Invalid("the first chunk is not JSON");
  if (json_length % 4 || 20 + static_cast<size_t>(json_length) > bytes.size())
    return Invalid("JSON chunk length not aligned or past the end");
  GlbChunks chunks;
  chunks.gltf = nlohmann::json::parse(bytes.substr(20, json_length), nullptr, false);
  if (chunks.gltf.is_discarded() || !chunks.gltf.is_object())
    return Invalid("JSON chunk does not parse");
  size_t at = 20 + json_length;
  if (at < bytes.size()) {
    if (at + 8 > bytes.size()) return Invalid("truncated BIN chunk header");
    const uint32_t bin_length = GetU32(bytes, at);
    if (GetU32(bytes, at + 4) != kChunkBin) return Invalid("the second chunk is not BIN");
    if (bin_length % 4 || at + 8 + bin_length != bytes.size())
      return Invalid("BIN chunk length not aligned or not up to the end");
    chunks.bin = bytes.substr(at + 8, bin_length);
  }
  return chunks;
}

// The buffer views and accessors of a glTF whose one buffer is the BIN
// chunk `bin`.
struct GlbBuffer {
  nlohmann::json views, accessors;
  const std::string* bin = nullptr;
};

// Checks the single buffer against the BIN chunk and every view against
// the buffer.
absl::StatusOr<GlbBuffer> CheckBuffer(const nlohmann::json& g, const std::string& bin) {
  const nlohmann::json buffers = g.value("buffers", nlohmann::json::array());
  if (buffers.size() != 1) return Invalid("expected exactly one buffer");
  const uint64_t buffer_length = buffers[0].value("byteLength", uint64_t{0});
  if (buffers[0].contains("uri")) return Invalid("buffer 0 has a uri; a .glb keeps it in BIN");
  if (buffer_length > bin.size() || bin.size() - buffer_length > 3)
    return Invalid(absl::StrCat("buffer byteLength ", buffer_length, " vs BIN chunk ", bin.size()));
  GlbBuffer b;
  b.views = g.value("bufferViews", nlohmann::json::array());
  for (size_t i = 0; i < b.views.size(); ++i) {
    const uint64_t off = b.views[i].value("byteOffset", uint64_t{0});
    const uint64_t len = b.views[i].value("byteLength", uint64_t{0});
    if (b.views[i].value("buffer", -1) != 0 || off + len > buffer_length)
      return Invalid(absl::StrFormat("bufferView %d is outside the buffer", i));
  }
  b.accessors = g.value("accessors", nlohmann::json::array());
  b.bin = &bin;
  return b;
}

// The elements of one accessor, checked to lie in its view.
struct AccessorData {
  int count = 0;
  const char* data = nullptr;
};

absl::StatusOr<AccessorData> AccessorBytes(const GlbBuffer& b, int index) {
  if (index < 0 || index >= static_cast<int>(b.accessors.size()))
    return Invalid(absl::StrFormat("accessor %d does not exist", index));
  const nlohmann::json& a = b.accessors[index];
  const int view = a.value("bufferView", -1);
  if (view < 0 || view >= static_cast<int>(b.views.size()))
    return Invalid(absl::StrFormat("accessor %d has no valid bufferView", index));
  const int csize = ComponentSize(a.value("componentType", 0));
  const int ccount = ComponentCount(a.value("type", ""));
  if (!csize || !ccount) return Invalid(absl::StrFormat("accessor %d: bad type", index));
  AccessorData d;
  d.count = a.value("count", 0);
  const uint64_t element = static_cast<uint64_t>(csize) * ccount;
  const uint64_t stride = b.views[view].value("byteStride", element);
  const uint64_t off = a.value("byteOffset", uint64_t{0});
  if (off % csize) return Invalid(absl::StrFormat("accessor %d: misaligned offset", index));
  const uint64_t need = d.count == 0 ? 0 : off + stride * (d.count - 1) + element;
  if (need > b.views[view].value("byteLength", uint64_t{0}))
    return Invalid(absl::StrFormat("accessor %d overruns bufferView %d", index, view));
  d.data = b.bin->data() + b.views[view].value("byteOffset", uint64_t{0}) + off;
  return d;
}

// Checks one triangle-list primitive and adds it to `out`.
absl::Status ReadPrimitive(const nlohmann::json& p, const GlbBuffer& b,
                           const nlohmann::json& materials, GlbContents& out) {
  if (p.value("mode", 4) != 4) return Invalid("a primitive is not a triangle list");
  if (!p.contains("attributes") || !p["attributes"].contains("POSITION"))
    return Invalid("a primitive has no POSITION");
  ISODEX_ASSIGN_OR_RETURN(const AccessorData positions,
                          AccessorBytes(b, p["attributes"]["POSITION"].get<int>()));
  if (p["attributes"].contains("NORMAL")) {
    ISODEX_ASSIGN_OR_RETURN(const AccessorData normals,
                            AccessorBytes(b, p["attributes"]["NORMAL"].get<int>()));
    if (normals.count != positions.count) return Invalid("NORMAL and POSITION counts differ");
  }
  if (!p.contains("indices")) return Invalid("a primitive has no indices");
  const int ia = p["indices"].get<int>();
  ISODEX_ASSIGN_OR_RETURN(const AccessorData indices, AccessorBytes(b, ia));
  if (indices.count % 3) return Invalid("index count not a multiple of 3");
  if (b.accessors[ia].value("componentType", 0) != kUnsignedInt)
    return Invalid("indices are not uint32");
  for (int k = 0; k < indices.count; ++k) {
    uint32_t v;
    std::memcpy(&v, indices.data + 4 * k, 4);
    if (v >= static_cast<uint32_t>(positions.count)) return Invalid("an index is out of range");
  }
  out.triangles += indices.count / 3;
  out.vertices += positions.count;
  out.primitive_faces.push_back(p.contains("extras") ? p["extras"].value("face", -1) : -1);
  const int mi = p.value("material", -1);
  if (mi < 0 || mi >= static_cast<int>(materials.size()))
    return Invalid("a primitive has no valid material");
  const nlohmann::json f = materials[mi]["pbrMetallicRoughness"].value(
      "baseColorFactor", nlohmann::json::array({1.0, 1.0, 1.0, 1.0}));
  auto channel = [&](int k) {
    return static_cast<int>(std::lround(255.0 * LinearToSrgb(f[k].get<double>())));
  };
  out.primitive_colors.push_back(
      absl::StrFormat("#%02x%02x%02x", channel(0), channel(1), channel(2)));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<GlbContents> ReadGlb(const std::string& bytes) {
  ISODEX_ASSIGN_OR_RETURN(GlbChunks chunks, ReadChunks(bytes));
  GlbContents out;
  out.gltf = std::move(chunks.gltf);
  const nlohmann::json& g = out.gltf;
  if (!g.contains("asset") || g["asset"].value("version", "") != "2.0")
    return Invalid("asset.version is not 2.0");
  ISODEX_ASSIGN_OR_RETURN(const GlbBuffer buffer, CheckBuffer(g, chunks.bin));
  const nlohmann::json materials = g.value("materials", nlohmann::json::array());
  const nlohmann::json meshes = g.value("meshes", nlohmann::json::array());
  for (const nlohmann::json& m : meshes)
    for (const nlohmann::json& p : m.value("primitives", nlohmann::json::array()))
      ISODEX_RETURN_IF_ERROR(ReadPrimitive(p, buffer, materials, out));
  if (g.contains("scenes") && !g["scenes"].empty() && g["scenes"][0].contains("extras"))
    out.isodex = g["scenes"][0]["extras"].value("isodex", nlohmann::json());
  return out;
}

}  // namespace isodex::cli
