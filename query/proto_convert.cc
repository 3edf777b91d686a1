#include "query/proto_convert.h"

#include "absl/strings/str_cat.h"

namespace isodex {
namespace {

void Put(const Vec3& v, v1::Vec3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}
Vec3 Get(const v1::Vec3& v) { return Vec3(v.x(), v.y(), v.z()); }

void Put(const Box3& b, v1::Box3* out) {
  Put(b.min, out->mutable_min());
  Put(b.max, out->mutable_max());
}
Box3 Get(const v1::Box3& b) {
  Box3 out;
  // An absent box is the empty box (min > max), as a default Box3.
  if (b.has_min()) out.min = Get(b.min());
  if (b.has_max()) out.max = Get(b.max());
  return out;
}

void Put(const RigidTransform& t, v1::RigidTransform* out) {
  out->clear_row_major_3x4();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out->add_row_major_3x4(t.rotation(r, c));
    out->add_row_major_3x4(t.translation(r));
  }
}
RigidTransform Get(const v1::RigidTransform& m) {
  RigidTransform t;
  if (m.row_major_3x4_size() != 12) return t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.rotation(r, c) = m.row_major_3x4(4 * r + c);
    t.translation(r) = m.row_major_3x4(4 * r + 3);
  }
  return t;
}

void Put(const IsometryParams& p, v1::IsometryParams* out) {
  out->set_class_(ToProto(p.cls));
  Put(p.axis_point, out->mutable_axis_point());
  Put(p.axis_direction, out->mutable_axis_direction());
  out->set_angle_rad(p.angle);
  Put(p.plane_point, out->mutable_plane_point());
  Put(p.plane_normal, out->mutable_plane_normal());
  Put(p.translation, out->mutable_translation());
}
IsometryParams Get(const v1::IsometryParams& p) {
  IsometryParams out;
  out.cls = FromProto(p.class_());
  if (p.has_axis_point()) out.axis_point = Get(p.axis_point());
  if (p.has_axis_direction()) out.axis_direction = Get(p.axis_direction());
  out.angle = p.angle_rad();
  if (p.has_plane_point()) out.plane_point = Get(p.plane_point());
  if (p.has_plane_normal()) out.plane_normal = Get(p.plane_normal());
  if (p.has_translation()) out.translation = Get(p.translation());
  return out;
}

void Put(const Patch& p, v1::Patch* out) {
  for (int32_t f : p.faces) out->add_faces(f);
  out->set_area(p.area);
  out->set_points(p.points);
}
Patch Get(const v1::Patch& p) {
  Patch out;
  out.faces.assign(p.faces().begin(), p.faces().end());
  out.area = p.area();
  out.points = p.points();
  return out;
}

constexpr GroupType kGroupTypes[] = {GroupType::kMirror,        GroupType::kCyclic,
                                     GroupType::kDihedral,      GroupType::kLinearPattern,
                                     GroupType::kRevolution,    GroupType::kExtrusion};
constexpr SurfaceType kSurfaceTypes[] = {
    SurfaceType::kPlane,    SurfaceType::kCylinder,   SurfaceType::kCone,
    SurfaceType::kSphere,   SurfaceType::kTorus,      SurfaceType::kBezier,
    SurfaceType::kBSpline,  SurfaceType::kRevolution, SurfaceType::kExtrusion,
    SurfaceType::kOffset,   SurfaceType::kOther};

GroupType GroupTypeFromName(const std::string& name) {
  for (GroupType t : kGroupTypes)
    if (GroupTypeName(t) == name) return t;
  return GroupType::kMirror;
}
SurfaceType SurfaceFromName(const std::string& name) {
  for (SurfaceType t : kSurfaceTypes)
    if (SurfaceTypeName(t) == name) return t;
  return SurfaceType::kOther;
}

}  // namespace

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  // The numbering of absl::StatusCode is that of grpc::StatusCode; an
  // unknown code (none exists today) becomes UNKNOWN.
  const int code = static_cast<int>(status.code());
  const grpc::StatusCode c = code >= 0 && code <= grpc::StatusCode::UNAUTHENTICATED
                                 ? static_cast<grpc::StatusCode>(code)
                                 : grpc::StatusCode::UNKNOWN;
  return grpc::Status(c, std::string(status.message()));
}

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

v1::ModelFormat ToProto(ModelFormat f) {
  switch (f) {
    case ModelFormat::kStep:
      return v1::MODEL_FORMAT_STEP;
    case ModelFormat::kIges:
      return v1::MODEL_FORMAT_IGES;
    case ModelFormat::kBrep:
      return v1::MODEL_FORMAT_BREP;
  }
  return v1::MODEL_FORMAT_UNSPECIFIED;
}

absl::StatusOr<std::optional<ModelFormat>> FromProto(v1::ModelFormat f, const char* field) {
  switch (f) {
    case v1::MODEL_FORMAT_UNSPECIFIED:
      return std::optional<ModelFormat>();
    case v1::MODEL_FORMAT_STEP:
      return std::optional<ModelFormat>(ModelFormat::kStep);
    case v1::MODEL_FORMAT_IGES:
      return std::optional<ModelFormat>(ModelFormat::kIges);
    case v1::MODEL_FORMAT_BREP:
      return std::optional<ModelFormat>(ModelFormat::kBrep);
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": unknown model format ", static_cast<int>(f)));
  }
}

std::string ExtensionOf(std::optional<ModelFormat> f) {
  return f ? std::string(FormatExtension(*f)) : ".model";
}

v1::PartStatus ToProto(PartStatus s) {
  return s == PartStatus::kFailed ? v1::PART_STATUS_FAILED : v1::PART_STATUS_INDEXED;
}

v1::IsometryClass ToProto(IsometryClass c) {
  // v1 numbers are the core values + 1 (0 is UNSPECIFIED).
  return static_cast<v1::IsometryClass>(static_cast<int>(c) + 1);
}
IsometryClass FromProto(v1::IsometryClass c) {
  const int v = static_cast<int>(c) - 1;
  return v >= 0 && v < kIsometryClassCount ? static_cast<IsometryClass>(v)
                                           : IsometryClass::kIdentity;
}

void ToProto(const PartSummary& s, v1::Part* out) {
  out->set_part_id(s.part_id);
  out->set_status(ToProto(s.status));
  out->set_error(s.error);
  out->set_source_path(s.source_path);
  out->set_sha256(s.sha256);
  out->set_detector_version(s.detector_version);
  out->set_indexed_at_unix(s.indexed_at_unix);
  out->set_format(ToProto(s.format));
  out->set_face_count(s.face_count);
  out->set_area(s.area);
  Put(s.bbox, out->mutable_bbox());
  out->set_diagonal(s.diagonal);
  out->set_symmetry_count(s.symmetry_count);
  out->set_group_count(s.group_count);
  out->set_signature_count(s.signature_count);
  out->set_source_unit(s.source_unit);
  out->set_unit_to_mm(s.unit_to_mm);
}

absl::StatusOr<ListOptions> FromProto(const v1::ListPartsRequest& r) {
  ListOptions list;
  if (r.page_size() < 0 || r.page_size() > kMaxPageSize)
    return absl::InvalidArgumentError(
        absl::StrCat("page_size: must be in [0, ", kMaxPageSize, "], got ", r.page_size()));
  list.page_size = r.page_size() == 0 ? 100 : r.page_size();
  list.page_token = r.page_token();
  switch (r.status_filter()) {
    case v1::PART_STATUS_UNSPECIFIED:
      break;
    case v1::PART_STATUS_INDEXED:
      list.status = PartStatus::kIndexed;
      break;
    case v1::PART_STATUS_FAILED:
      list.status = PartStatus::kFailed;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("status_filter: unknown status ", r.status_filter()));
  }
  return list;
}

absl::StatusOr<SimilarQuery> FromProto(const v1::FindSimilarPartsRequest& r) {
  SimilarQuery query;
  if (r.top_k() < 0 || r.top_k() > 1000)
    return absl::InvalidArgumentError(absl::StrCat("top_k: must be in [0, 1000], got ", r.top_k()));
  query.top_k = r.top_k() == 0 ? 10 : r.top_k();
  if (!(r.min_score() >= 0.0 && r.min_score() <= 1.0))
    return absl::InvalidArgumentError(
        absl::StrCat("min_score: must be in [0, 1], got ", r.min_score()));
  query.min_score = r.min_score();
  switch (r.mirrored()) {
    case v1::MIRRORED_MODE_INCLUDE:
      query.mirrored = MirroredMode::kInclude;
      break;
    case v1::MIRRORED_MODE_EXCLUDE:
      query.mirrored = MirroredMode::kExclude;
      break;
    case v1::MIRRORED_MODE_ONLY:
      query.mirrored = MirroredMode::kOnly;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat("mirrored: unknown mode ", r.mirrored()));
  }
  query.faces.assign(r.face_ids().begin(), r.face_ids().end());
  if (r.query_case() == v1::FindSimilarPartsRequest::kPartId) query.part_id = r.part_id();
  return query;
}

PartSummary FromProto(const v1::Part& p) {
  PartSummary s;
  s.part_id = p.part_id();
  s.status = p.status() == v1::PART_STATUS_FAILED ? PartStatus::kFailed : PartStatus::kIndexed;
  s.error = p.error();
  s.source_path = p.source_path();
  s.sha256 = p.sha256();
  s.detector_version = p.detector_version();
  s.indexed_at_unix = p.indexed_at_unix();
  absl::StatusOr<std::optional<ModelFormat>> f = FromProto(p.format(), "format");
  s.format = f.ok() && f->has_value() ? **f : ModelFormat::kBrep;
  s.face_count = p.face_count();
  s.area = p.area();
  s.bbox = Get(p.bbox());
  s.diagonal = p.diagonal();
  s.symmetry_count = p.symmetry_count();
  s.group_count = p.group_count();
  s.signature_count = p.signature_count();
  s.source_unit = p.source_unit();
  s.unit_to_mm = p.unit_to_mm();
  return s;
}

void ToProto(const ModelInfo& m, v1::ModelInfo* out) {
  out->set_path(m.path);
  out->set_format(ToProto(m.format));
  out->set_source_unit(m.source_unit);
  out->set_unit_to_mm(m.unit_to_mm);
  for (const FaceInfo& f : m.faces) {
    v1::Face* face = out->add_faces();
    face->set_index(f.index);
    face->set_surface(std::string(SurfaceTypeName(f.surface)));
    face->set_reversed(f.reversed);
    face->set_area(f.area);
    Put(f.bbox, face->mutable_bbox());
  }
  Put(m.bbox, out->mutable_bbox());
  out->set_diagonal(m.diagonal);
  out->set_area(m.area);
  Put(m.centroid, out->mutable_centroid());
}

ModelInfo FromProto(const v1::ModelInfo& m) {
  ModelInfo out;
  out.path = m.path();
  absl::StatusOr<std::optional<ModelFormat>> f = FromProto(m.format(), "format");
  out.format = f.ok() && f->has_value() ? **f : ModelFormat::kBrep;
  out.source_unit = m.source_unit();
  out.unit_to_mm = m.unit_to_mm();
  for (const v1::Face& face : m.faces()) {
    FaceInfo fi;
    fi.index = face.index();
    fi.surface = SurfaceFromName(face.surface());
    fi.reversed = face.reversed();
    fi.area = face.area();
    fi.bbox = Get(face.bbox());
    out.faces.push_back(fi);
  }
  out.bbox = Get(m.bbox());
  out.diagonal = m.diagonal();
  out.area = m.area();
  if (m.has_centroid()) out.centroid = Get(m.centroid());
  return out;
}

void ToProto(const Detection& d, v1::Detection* out) {
  for (const ClassClusters& c : d.classes) {
    v1::ClassClusters* pc = out->add_classes();
    pc->set_class_(ToProto(c.cls));
    pc->set_votes(c.votes);
    pc->set_noise(c.noise);
    for (const ClusterSummary& s : c.clusters) {
      v1::Cluster* cl = pc->add_clusters();
      Put(s.representative, cl->mutable_representative());
      cl->set_size(s.size);
      cl->set_spread(s.spread);
      cl->set_symmetry(s.symmetry);
    }
  }
  for (const Symmetry& s : d.symmetries) {
    v1::Symmetry* ps = out->add_symmetries();
    ps->set_id(s.id);
    Put(s.params, ps->mutable_params());
    Put(s.transform, ps->mutable_transform());
    Put(s.patch_a, ps->mutable_patch_a());
    Put(s.patch_b, ps->mutable_patch_b());
    ps->set_support(s.support);
    ps->set_rms_deviation(s.rms_deviation);
    ps->set_coverage(s.coverage);
  }
  for (const SymmetryGroup& g : d.groups) {
    v1::SymmetryGroup* pg = out->add_groups();
    pg->set_type(std::string(GroupTypeName(g.type)));
    pg->set_order(g.order);
    for (int32_t m : g.members) pg->add_members(m);
    Put(g.axis_point, pg->mutable_axis_point());
    Put(g.axis_direction, pg->mutable_axis_direction());
    Put(g.step, pg->mutable_step());
    for (int32_t f : g.faces) pg->add_faces(f);
    pg->set_coverage(g.coverage);
  }
  v1::StageTimings* t = out->mutable_timings();
  t->set_read_ms(d.timings.read_ms);
  t->set_sample_ms(d.timings.sample_ms);
  t->set_pair_ms(d.timings.pair_ms);
  t->set_cluster_ms(d.timings.cluster_ms);
  t->set_validate_ms(d.timings.validate_ms);
  t->set_total_ms(d.timings.total_ms);
  out->set_net_points(d.net_points);
  out->set_pairing_points(d.pairing_points);
  out->set_spacing(d.spacing);
  out->set_seed(d.seed);
}

Detection FromProto(const v1::Detection& d) {
  Detection out;
  for (const v1::ClassClusters& pc : d.classes()) {
    ClassClusters c;
    c.cls = FromProto(pc.class_());
    c.votes = pc.votes();
    c.noise = pc.noise();
    for (const v1::Cluster& cl : pc.clusters()) {
      ClusterSummary s;
      s.representative = Get(cl.representative());
      s.size = cl.size();
      s.spread = cl.spread();
      s.symmetry = cl.symmetry();
      c.clusters.push_back(s);
    }
    out.classes.push_back(std::move(c));
  }
  for (const v1::Symmetry& ps : d.symmetries()) {
    Symmetry s;
    s.id = ps.id();
    s.params = Get(ps.params());
    s.transform = Get(ps.transform());
    s.patch_a = Get(ps.patch_a());
    s.patch_b = Get(ps.patch_b());
    s.support = ps.support();
    s.rms_deviation = ps.rms_deviation();
    s.coverage = ps.coverage();
    out.symmetries.push_back(std::move(s));
  }
  for (const v1::SymmetryGroup& pg : d.groups()) {
    SymmetryGroup g;
    g.type = GroupTypeFromName(pg.type());
    g.order = pg.order();
    g.members.assign(pg.members().begin(), pg.members().end());
    if (pg.has_axis_point()) g.axis_point = Get(pg.axis_point());
    if (pg.has_axis_direction()) g.axis_direction = Get(pg.axis_direction());
    if (pg.has_step()) g.step = Get(pg.step());
    g.faces.assign(pg.faces().begin(), pg.faces().end());
    g.coverage = pg.coverage();
    out.groups.push_back(std::move(g));
  }
  const v1::StageTimings& t = d.timings();
  out.timings.read_ms = t.read_ms();
  out.timings.sample_ms = t.sample_ms();
  out.timings.pair_ms = t.pair_ms();
  out.timings.cluster_ms = t.cluster_ms();
  out.timings.validate_ms = t.validate_ms();
  out.timings.total_ms = t.total_ms();
  out.net_points = d.net_points();
  out.pairing_points = d.pairing_points();
  out.spacing = d.spacing();
  out.seed = d.seed();
  return out;
}

void ToProto(const SimilarResponse& r, v1::FindSimilarPartsResponse* out) {
  out->set_query_part_id(r.query_part_id);
  for (int32_t f : r.faces) out->add_face_ids(f);
  for (const SimilarResult& s : r.results) {
    v1::SimilarPart* p = out->add_results();
    p->set_part_id(s.part_id);
    p->set_rank(s.rank);
    p->set_score(s.score);
    p->set_class_(ToProto(s.cls));
    p->set_mirrored(s.mirrored);
    Put(s.transform, p->mutable_transform());
    p->set_coverage_query(s.coverage_query);
    p->set_coverage_candidate(s.coverage_candidate);
    p->set_rms_deviation(s.rms_deviation);
    for (const FaceMatch& m : s.matches) {
      v1::FaceMatch* pm = p->add_matches();
      for (int32_t f : m.query_faces) pm->add_query_faces(f);
      for (int32_t f : m.candidate_faces) pm->add_candidate_faces(f);
    }
    p->set_descriptor_distance(s.descriptor_distance);
  }
  out->set_rank_ms(r.rank_ms);
  out->set_verify_ms(r.verify_ms);
}

SimilarResponse FromProto(const v1::FindSimilarPartsResponse& r) {
  SimilarResponse out;
  out.query_part_id = r.query_part_id();
  out.faces.assign(r.face_ids().begin(), r.face_ids().end());
  for (const v1::SimilarPart& p : r.results()) {
    SimilarResult s;
    s.part_id = p.part_id();
    s.rank = p.rank();
    s.score = p.score();
    s.cls = FromProto(p.class_());
    s.mirrored = p.mirrored();
    s.transform = Get(p.transform());
    s.coverage_query = p.coverage_query();
    s.coverage_candidate = p.coverage_candidate();
    s.rms_deviation = p.rms_deviation();
    for (const v1::FaceMatch& pm : p.matches()) {
      FaceMatch m;
      m.query_faces.assign(pm.query_faces().begin(), pm.query_faces().end());
      m.candidate_faces.assign(pm.candidate_faces().begin(), pm.candidate_faces().end());
      s.matches.push_back(std::move(m));
    }
    s.descriptor_distance = p.descriptor_distance();
    out.results.push_back(std::move(s));
  }
  out.rank_ms = r.rank_ms();
  out.verify_ms = r.verify_ms();
  return out;
}

}  // namespace isodex
