#include "tests/util/legacy_rows.h"

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/status_macros.h"
#include "storage/record_codec.h"
#include "storage/sql_rows.h"

namespace isodex::testing {
namespace {

// The isometry classes of a detection and their clusters.
absl::Status InsertClasses(SqlConnection& db, const Detection& d, int64_t key) {
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> cls_rows,
      db.PrepareRows("INSERT INTO isometry_classes (part, ordinal, cls, votes, "
                 "noise) VALUES (?, ?, ?, ?, ?)"));
  SqlStatement& cls = *cls_rows;
  static const std::string kClusterSql =
      absl::StrCat("INSERT INTO clusters (part, class_ordinal, ordinal, ",
                   ParamColumns("r_"), ", size, spread, symmetry) VALUES (",
                   Placeholders(3 + kParamColumnCount + 3), ")");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> cluster_rows, db.PrepareRows(kClusterSql));
  SqlStatement& cluster = *cluster_rows;
  for (size_t c = 0; c < d.classes.size(); ++c) {
    const ClassClusters& cc = d.classes[c];
    Binder b(cls);
    b.Int(key)
        .Int(static_cast<int64_t>(c))
        .Int(static_cast<int>(cc.cls))
        .Int(cc.votes)
        .Int(cc.noise);
    ISODEX_RETURN_IF_ERROR(b.status());
    ISODEX_RETURN_IF_ERROR(cls.Run());
    ISODEX_RETURN_IF_ERROR(cls.Reset());
    for (size_t k = 0; k < cc.clusters.size(); ++k) {
      const ClusterSummary& s = cc.clusters[k];
      Binder bc(cluster);
      bc.Int(key)
          .Int(static_cast<int64_t>(c))
          .Int(static_cast<int64_t>(k))
          .Params(s.representative)
          .Int(s.size)
          .Double(s.spread)
          .Int(s.symmetry);
      ISODEX_RETURN_IF_ERROR(bc.status());
      ISODEX_RETURN_IF_ERROR(cluster.Run());
      ISODEX_RETURN_IF_ERROR(cluster.Reset());
    }
  }
  return absl::OkStatus();
}

// The symmetries and the faces of their patches.
absl::Status InsertSymmetries(SqlConnection& db, const Detection& d, int64_t key,
                              bool patch_faces_blob) {
  const std::string sql = absl::StrCat(
      "INSERT INTO symmetries (part, ordinal, symmetry_id, ",
      ParamColumns("p_"), ", ", kTransformColumns,
      ", support, rms_deviation, coverage, a_area, a_points, b_area, "
      "b_points", patch_faces_blob ? ", patch_faces" : "", ") VALUES (",
      Placeholders(3 + kParamColumnCount + kTransformColumnCount + (patch_faces_blob ? 8 : 7)),
      ")");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> sym_rows, db.PrepareRows(sql));
  SqlStatement& sym = *sym_rows;
  for (size_t s = 0; s < d.symmetries.size(); ++s) {
    const Symmetry& y = d.symmetries[s];
    Binder b(sym);
    b.Int(key)
        .Int(static_cast<int64_t>(s))
        .Int(y.id)
        .Params(y.params)
        .Transform(y.transform)
        .Int(y.support)
        .Double(y.rms_deviation)
        .Double(y.coverage)
        .Double(y.patch_a.area)
        .Int(y.patch_a.points)
        .Double(y.patch_b.area)
        .Int(y.patch_b.points);
    if (patch_faces_blob) b.Blob(EncodePatchFaces(y.patch_a.faces, y.patch_b.faces));
    ISODEX_RETURN_IF_ERROR(b.status());
    ISODEX_RETURN_IF_ERROR(sym.Run());
    ISODEX_RETURN_IF_ERROR(sym.Reset());
  }
  return absl::OkStatus();
}

// The symmetry groups, their members and their faces.
absl::Status InsertGroups(SqlConnection& db, const Detection& d, int64_t key) {
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> group_rows,
      db.PrepareRows("INSERT INTO symmetry_groups (part, ordinal, group_type, "
                 "group_order, axis_point_x, axis_point_y, axis_point_z, "
                 "axis_direction_x, axis_direction_y, axis_direction_z, "
                 "step_x, step_y, step_z, coverage) VALUES (" +
                 Placeholders(14) + ")"));
  SqlStatement& group = *group_rows;
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> member_rows,
      db.PrepareRows("INSERT INTO group_members (part, group_ordinal, position, "
                 "symmetry_id) VALUES (?, ?, ?, ?)"));
  SqlStatement& member = *member_rows;
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> group_face_rows,
      db.PrepareRows("INSERT INTO group_faces (part, group_ordinal, position, face) "
                 "VALUES (?, ?, ?, ?)"));
  SqlStatement& group_face = *group_face_rows;
  for (size_t g = 0; g < d.groups.size(); ++g) {
    const SymmetryGroup& sg = d.groups[g];
    Binder b(group);
    b.Int(key)
        .Int(static_cast<int64_t>(g))
        .Int(static_cast<int>(sg.type))
        .Int(sg.order)
        .Vec(sg.axis_point)
        .Vec(sg.axis_direction)
        .Vec(sg.step)
        .Double(sg.coverage);
    ISODEX_RETURN_IF_ERROR(b.status());
    ISODEX_RETURN_IF_ERROR(group.Run());
    ISODEX_RETURN_IF_ERROR(group.Reset());
    for (size_t m = 0; m < sg.members.size(); ++m) {
      Binder bm(member);
      bm.Int(key)
          .Int(static_cast<int64_t>(g))
          .Int(static_cast<int64_t>(m))
          .Int(sg.members[m]);
      ISODEX_RETURN_IF_ERROR(bm.status());
      ISODEX_RETURN_IF_ERROR(member.Run());
      ISODEX_RETURN_IF_ERROR(member.Reset());
    }
    for (size_t f = 0; f < sg.faces.size(); ++f) {
      Binder bf(group_face);
      bf.Int(key).Int(static_cast<int64_t>(g)).Int(static_cast<int64_t>(f)).Int(sg.faces[f]);
      ISODEX_RETURN_IF_ERROR(bf.status());
      ISODEX_RETURN_IF_ERROR(group_face.Run());
      ISODEX_RETURN_IF_ERROR(group_face.Reset());
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status InsertFaceRows(SqlConnection& db, const PartRecord& r, int64_t key) {
  static const std::string kSql = absl::StrCat(
      "INSERT INTO faces (part, face_index, surface, reversed, area, ",
      kBoxColumns, ", signature_count, descriptor, signatures) VALUES (",
      Placeholders(14), ")");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> stmt_rows, db.PrepareRows(kSql));
  SqlStatement& stmt = *stmt_rows;
  size_t next_signatures = 0;
  for (size_t i = 0; i < r.model.faces.size(); ++i) {
    const FaceInfo& f = r.model.faces[i];
    const FaceSignatures* sig = nullptr;
    if (next_signatures < r.signatures.size() && r.signatures[next_signatures].face == f.index)
      sig = &r.signatures[next_signatures++];
    Binder b(stmt);
    b.Int(key)
        .Int(f.index)
        .Int(static_cast<int>(f.surface))
        .Int(f.reversed ? 1 : 0)
        .Double(f.area)
        .Box(f.bbox)
        .Int(sig ? static_cast<int64_t>(sig->points.size()) : 0);
    if (r.descriptors.per_face.empty()) {
      b.Null();
    } else {
      b.Blob(EncodeFloats(r.descriptors.per_face[i]));
    }
    b.Null();  // version 3: the signatures are in parts.signatures
    ISODEX_RETURN_IF_ERROR(b.status());
    ISODEX_RETURN_IF_ERROR(stmt.Run());
    ISODEX_RETURN_IF_ERROR(stmt.Reset());
  }
  return absl::OkStatus();
}

absl::Status InsertDetectionRows(SqlConnection& db, const Detection& d, int64_t key,
                                 bool patch_faces_blob) {
  ISODEX_RETURN_IF_ERROR(InsertClasses(db, d, key));
  ISODEX_RETURN_IF_ERROR(InsertSymmetries(db, d, key, patch_faces_blob));
  return InsertGroups(db, d, key);
}


}  // namespace isodex::testing
