#include "storage/part_rows.h"

#include <memory>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "storage/record_checks.h"
#include "storage/record_codec.h"
#include "storage/sql_rows.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// `signatures`: the part's signature blob (layout 2), empty for none;
// `face_table`: its face table blob (the faces, their descriptors and the
// adjacency, which the adjacency column then leaves empty); `detection`:
// its detection blob (classes, clusters, symmetries, groups: no rows).
absl::Status InsertPart(SqlConnection& db, const PartRecord& r, const std::string& signatures,
                        const std::string& face_table, const std::string& detection,
                        const ChunkStamp& sig, const ChunkStamp& global,
                        const ChunkStamp& face_desc, int32_t face_dims,
                        int64_t* key) {
  static const std::string kSql = absl::StrCat(
      "INSERT INTO parts (part_id, source_path, model_path, sha256, format, "
      "source_unit, unit_to_mm, ",
      kBoxColumns,
      ", diagonal, area, centroid_x, centroid_y, centroid_z, face_count, "
      "symmetry_count, group_count, detector_version, indexed_at, status, "
      "error, net_points, pairing_points, spacing, seed, read_ms, sample_ms, "
      "pair_ms, cluster_ms, validate_ms, total_ms, adjacency, "
      "signature_count, signature_rows, signature_hash, global_dims, "
      "global_hash, face_descriptor_dims, face_descriptor_rows, "
      "face_descriptor_hash, global_descriptor, signature_spacing, signatures, face_table, "
      "detection) VALUES (",
      Placeholders(49), ") RETURNING id");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> stmt_rows, db.PrepareRows(kSql));
  SqlStatement& stmt = *stmt_rows;
  const ModelInfo& m = r.model;
  const Detection& d = r.detection;
  int64_t signature_count = 0;
  for (const FaceSignatures& f : r.signatures)
    signature_count += static_cast<int64_t>(f.points.size());
  Binder b(stmt);
  b.Text(r.part_id)
      .Text(r.source_path)
      .Text(m.path)
      .Text(r.sha256)
      .Int(static_cast<int>(m.format))
      .Text(m.source_unit)
      .Double(m.unit_to_mm)
      .Box(m.bbox)
      .Double(m.diagonal)
      .Double(m.area)
      .Vec(m.centroid)
      .Int(static_cast<int64_t>(m.faces.size()))
      .Int(static_cast<int64_t>(d.symmetries.size()))
      .Int(static_cast<int64_t>(d.groups.size()))
      .Text(r.detector_version)
      .Int(r.indexed_at_unix)
      .Text(PartStatusName(r.status))
      .Text(r.error)
      .Int(d.net_points)
      .Int(d.pairing_points)
      .Double(d.spacing)
      .Int(static_cast<int64_t>(d.seed))
      .Double(d.timings.read_ms)
      .Double(d.timings.sample_ms)
      .Double(d.timings.pair_ms)
      .Double(d.timings.cluster_ms)
      .Double(d.timings.validate_ms)
      .Double(d.timings.total_ms)
      .Blob(std::string())  // schema v4: the adjacency is in the face table
      .Int(signature_count)
      .Int(sig.rows)
      .Int(HashToInt(sig.hash))
      .Int(static_cast<int64_t>(r.descriptors.global.size()))
      .Int(HashToInt(global.hash))
      .Int(face_dims)
      .Int(face_desc.rows)
      .Int(HashToInt(face_desc.hash));
  if (r.descriptors.global.empty()) {
    b.Null();
  } else {
    b.Blob(EncodeFloats(r.descriptors.global));
  }
  b.Double(r.signature_spacing);
  if (signatures.empty()) {
    b.Null();
  } else {
    b.Blob(signatures);
  }
  b.Blob(face_table);
  b.Blob(detection);
  ISODEX_RETURN_IF_ERROR(b.status());
  ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
  if (!row) return absl::InternalError("INSERT INTO parts returned no key");
  *key = stmt.ColumnInt(0);
  ISODEX_ASSIGN_OR_RETURN(bool more, stmt.Step());  // completes the statement
  if (more) return absl::InternalError("INSERT INTO parts returned two keys");
  if (*key > kMaxPartKey)
    return absl::ResourceExhaustedError(
        absl::StrCat("part keys exhausted (", *key, ")"));
  return absl::OkStatus();
}

// Also returns each face row's signature_count in *counts.
absl::Status ReadFaces(SqlConnection& db, int64_t key, int32_t face_dims,
                       PartRecord* rec, std::vector<int64_t>* counts) {
  static const std::string kSql = absl::StrCat(
      "SELECT face_index, surface, reversed, area, ", kBoxColumns,
      ", signature_count, descriptor, signatures FROM faces WHERE part = ? "
      "ORDER BY face_index");
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> stmt_rows, db.PrepareRows(kSql));
  SqlStatement& stmt = *stmt_rows;
  ISODEX_RETURN_IF_ERROR(stmt.BindInt(1, key));
  while (true) {
    ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
    if (!row) break;
    Reader r(stmt);
    FaceInfo f;
    f.index = static_cast<int32_t>(r.Int());
    f.surface = static_cast<SurfaceType>(r.Int());
    f.reversed = r.Int() != 0;
    f.area = r.Double();
    f.bbox = r.Box();
    const int64_t signature_count = r.Int();
    counts->push_back(signature_count);
    if (face_dims > 0) {
      if (r.IsNull())
        return absl::DataLossError(absl::StrCat(
            "part key ", key, ": face ", f.index, " lacks its descriptor"));
      ISODEX_ASSIGN_OR_RETURN(std::vector<float> desc, DecodeFloats(r.Blob()));
      if (static_cast<int32_t>(desc.size()) != face_dims)
        return absl::DataLossError(absl::StrCat(
            "part key ", key, ": face ", f.index, " descriptor of dimension ",
            desc.size(), ", expected ", face_dims));
      rec->descriptors.per_face.push_back(std::move(desc));
    } else {
      r.Skip();
    }
    if (!r.IsNull()) {  // a row of schema version 2: layout 1
      ISODEX_ASSIGN_OR_RETURN(std::vector<StoredSignature> points,
                              DecodeSignatures(r.Blob()));
      if (static_cast<int64_t>(points.size()) != signature_count)
        return absl::DataLossError(absl::StrCat(
            "part key ", key, ": face ", f.index, " holds ", points.size(),
            " signatures, its row says ", signature_count));
      rec->signatures.push_back({f.index, std::move(points)});
    }
    rec->model.faces.push_back(f);
  }
  return absl::OkStatus();
}

// The faces, descriptors and adjacency of a face table blob (schema v4).
// Also returns each face's signature count in *counts.
absl::Status ReadFaceTable(std::string_view blob, int64_t key, int32_t face_dims,
                           PartRecord* rec, std::vector<int64_t>* counts) {
  absl::StatusOr<FaceTable> t = DecodeFaceTable(blob);
  if (!t.ok())
    return absl::DataLossError(absl::StrCat("part key ", key, ": ", t.status().message()));
  const int32_t dims = t->descriptors.empty() ? 0 : static_cast<int32_t>(t->descriptors[0].size());
  if (dims != face_dims)
    return absl::DataLossError(absl::StrCat("part key ", key, ": face descriptors of dimension ",
                                            dims, ", its row says ", face_dims));
  rec->model.faces = std::move(t->faces);
  rec->model.adjacency = std::move(t->adjacency);
  rec->descriptors.per_face = std::move(t->descriptors);
  *counts = std::move(t->signature_counts);
  return absl::OkStatus();
}

// The signatures of a part blob (layout 2), checked against the faces'
// signature counts (`counts`, by face row) and against per-face blobs.
absl::Status ReadPartSignatures(std::string_view blob, int64_t key,
                                const std::vector<int64_t>& counts, PartRecord* rec) {
  if (!rec->signatures.empty())
    return absl::DataLossError(absl::StrCat(
        "part key ", key, ": signatures stored both per face and per part"));
  absl::StatusOr<std::vector<FaceSignatures>> decoded = DecodePartSignatures(blob);
  if (!decoded.ok())
    return absl::DataLossError(absl::StrCat("part key ", key, ": ", decoded.status().message()));
  rec->signatures = *std::move(decoded);
  std::vector<int64_t> held(counts.size(), 0);
  for (const FaceSignatures& f : rec->signatures) {
    if (f.face < 0 || static_cast<size_t>(f.face) >= counts.size())
      return absl::DataLossError(absl::StrCat("part key ", key, ": signatures of face ",
                                              f.face, ", the part has ", counts.size(),
                                              " faces"));
    held[f.face] = static_cast<int64_t>(f.points.size());
  }
  for (size_t i = 0; i < counts.size(); ++i)
    if (held[i] != counts[i])
      return absl::DataLossError(absl::StrCat("part key ", key, ": face ", i, " holds ",
                                              held[i], " signatures, its row says ",
                                              counts[i]));
  return absl::OkStatus();
}

// Runs `sql`, whose one parameter is the part key, and hands each row to
// `row` (a Reader at its first column); stops at the first error.
template <typename RowFn>
absl::Status ForEachRow(SqlConnection& db, const std::string& sql, int64_t key, RowFn&& row) {
  ISODEX_ASSIGN_OR_RETURN(std::unique_ptr<SqlStatement> stmt_rows, db.PrepareRows(sql));
  SqlStatement& stmt = *stmt_rows;
  ISODEX_RETURN_IF_ERROR(stmt.BindInt(1, key));
  while (true) {
    ISODEX_ASSIGN_OR_RETURN(bool more, stmt.Step());
    if (!more) return absl::OkStatus();
    Reader r(stmt);
    ISODEX_RETURN_IF_ERROR(row(r));
  }
}

// The element `i` of `items`, or DataLoss naming what pointed at it.
template <typename T>
absl::StatusOr<T*> Owner(std::vector<T>& items, int64_t i, int64_t key, const char* what) {
  if (i < 0 || i >= static_cast<int64_t>(items.size()))
    return absl::DataLossError(absl::StrCat("part key ", key, ": ", what, " ", i));
  return &items[i];
}

absl::Status ReadDetection(SqlConnection& db, int64_t key, Detection* d) {
  ISODEX_RETURN_IF_ERROR(ForEachRow(
      db, "SELECT cls, votes, noise FROM isometry_classes WHERE part = ? ORDER BY ordinal", key,
      [&](Reader& r) {
        ClassClusters cc;
        cc.cls = static_cast<IsometryClass>(r.Int());
        cc.votes = static_cast<int32_t>(r.Int());
        cc.noise = static_cast<int32_t>(r.Int());
        d->classes.push_back(std::move(cc));
        return absl::OkStatus();
      }));
  static const std::string kClusterSql = absl::StrCat(
      "SELECT class_ordinal, ", ParamColumns("r_"),
      ", size, spread, symmetry FROM clusters WHERE part = ? ORDER BY "
      "class_ordinal, ordinal");
  ISODEX_RETURN_IF_ERROR(ForEachRow(db, kClusterSql, key, [&](Reader& r) -> absl::Status {
    ISODEX_ASSIGN_OR_RETURN(ClassClusters * cc,
                            Owner(d->classes, r.Int(), key, "cluster of missing class"));
    ClusterSummary s;
    s.representative = r.Params();
    s.size = static_cast<int32_t>(r.Int());
    s.spread = r.Double();
    s.symmetry = static_cast<int32_t>(r.Int());
    cc->clusters.push_back(s);
    return absl::OkStatus();
  }));
  static const std::string kSymmetrySql = absl::StrCat(
      "SELECT symmetry_id, ", ParamColumns("p_"), ", ", kTransformColumns,
      ", support, rms_deviation, coverage, a_area, a_points, b_area, "
      "b_points, patch_faces FROM symmetries WHERE part = ? ORDER BY ordinal");
  std::vector<bool> in_blob;  // by ordinal: patch faces read from the blob
  ISODEX_RETURN_IF_ERROR(ForEachRow(db, kSymmetrySql, key, [&](Reader& r) -> absl::Status {
    Symmetry y;
    y.id = static_cast<int32_t>(r.Int());
    y.params = r.Params();
    y.transform = r.Transform();
    y.support = static_cast<int32_t>(r.Int());
    y.rms_deviation = r.Double();
    y.coverage = r.Double();
    y.patch_a.area = r.Double();
    y.patch_a.points = static_cast<int32_t>(r.Int());
    y.patch_b.area = r.Double();
    y.patch_b.points = static_cast<int32_t>(r.Int());
    in_blob.push_back(!r.IsNull());
    if (in_blob.back()) {  // schema v3; NULL: rows of symmetry_faces (v2)
      if (absl::Status s = DecodePatchFaces(r.Blob(), &y.patch_a.faces, &y.patch_b.faces);
          !s.ok())
        return absl::DataLossError(absl::StrCat("part key ", key, ": symmetry ",
                                                d->symmetries.size(), ": ", s.message()));
    }
    d->symmetries.push_back(std::move(y));
    return absl::OkStatus();
  }));
  ISODEX_RETURN_IF_ERROR(ForEachRow(
      db,
      "SELECT symmetry_ordinal, side, face_index FROM symmetry_faces WHERE part = ? "
      "ORDER BY symmetry_ordinal, side, position",
      key, [&](Reader& r) -> absl::Status {
        const int64_t ordinal = r.Int();
        ISODEX_ASSIGN_OR_RETURN(
            Symmetry * y, Owner(d->symmetries, ordinal, key, "patch face of missing symmetry"));
        if (in_blob[ordinal])
          return absl::DataLossError(absl::StrCat(
              "part key ", key, ": symmetry ", ordinal, " has patch faces in rows and a blob"));
        Patch& patch = r.Int() == 0 ? y->patch_a : y->patch_b;
        patch.faces.push_back(static_cast<int32_t>(r.Int()));
        return absl::OkStatus();
      }));
  ISODEX_RETURN_IF_ERROR(ForEachRow(
      db,
      "SELECT group_type, group_order, axis_point_x, axis_point_y, axis_point_z, "
      "axis_direction_x, axis_direction_y, axis_direction_z, step_x, step_y, step_z, "
      "coverage FROM symmetry_groups WHERE part = ? ORDER BY ordinal",
      key, [&](Reader& r) {
        SymmetryGroup g;
        g.type = static_cast<GroupType>(r.Int());
        g.order = static_cast<int32_t>(r.Int());
        g.axis_point = r.Vec();
        g.axis_direction = r.Vec();
        g.step = r.Vec();
        g.coverage = r.Double();
        d->groups.push_back(std::move(g));
        return absl::OkStatus();
      }));
  ISODEX_RETURN_IF_ERROR(ForEachRow(
      db,
      "SELECT group_ordinal, symmetry_id FROM group_members WHERE part = ? "
      "ORDER BY group_ordinal, position",
      key, [&](Reader& r) -> absl::Status {
        ISODEX_ASSIGN_OR_RETURN(SymmetryGroup * g,
                                Owner(d->groups, r.Int(), key, "member of missing group"));
        g->members.push_back(static_cast<int32_t>(r.Int()));
        return absl::OkStatus();
      }));
  return ForEachRow(db,
                    "SELECT group_ordinal, face FROM group_faces WHERE part = ? "
                    "ORDER BY group_ordinal, position",
                    key, [&](Reader& r) -> absl::Status {
                      ISODEX_ASSIGN_OR_RETURN(
                          SymmetryGroup * g,
                          Owner(d->groups, r.Int(), key, "face of missing group"));
                      g->faces.push_back(static_cast<int32_t>(r.Int()));
                      return absl::OkStatus();
                    });
}

}  // namespace

absl::Status InsertPartRows(SqlConnection& db, const PartRecord& record,
                            int64_t* key) {
  // Stamps do not depend on the key. The signature rows are those of the
  // quantised signatures, as Get reads them back.
  std::string blob;
  std::vector<FaceSignatures> quantised;
  if (!record.signatures.empty()) {
    blob = EncodePartSignatures(record.signatures);
    ISODEX_ASSIGN_OR_RETURN(quantised, DecodePartSignatures(blob));
  }
  // The face table keeps the descriptors as they are.
  absl::StatusOr<std::string> face_table = EncodeFaceTable(FaceTableOf(record));
  if (!face_table.ok())
    return absl::InvalidArgumentError(
        absl::StrCat("part '", record.part_id, "': ", face_table.status().message()));
  const ChunkStamp sig = StampOf(SignatureChunk(0, quantised));
  const ChunkStamp global =
      StampOf(GlobalDescriptorChunk(0, record.descriptors));
  const VectorChunk face_chunk = FaceDescriptorChunk(0, record.descriptors);
  const ChunkStamp face_desc = StampOf(face_chunk);
  absl::StatusOr<std::string> detection = EncodeDetectionBlob(record.detection);
  if (!detection.ok())
    return absl::InvalidArgumentError(
        absl::StrCat("part '", record.part_id, "': ", detection.status().message()));
  return InsertPart(db, record, blob, *face_table, *detection, sig, global, face_desc,
                    face_chunk.dims, key);
}

absl::StatusOr<PartRecord> ReadPartRows(SqlConnection& db,
                                        const std::string& part_id) {
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> stmt_rows,
      db.PrepareRows(absl::StrCat(
          "SELECT id, source_path, model_path, sha256, format, source_unit, "
          "unit_to_mm, ",
          kBoxColumns,
          ", diagonal, area, centroid_x, centroid_y, centroid_z, "
          "detector_version, indexed_at, status, error, net_points, "
          "pairing_points, spacing, seed, read_ms, sample_ms, pair_ms, "
          "cluster_ms, validate_ms, total_ms, adjacency, face_descriptor_dims, "
          "global_dims, global_descriptor, signature_spacing, signatures, face_table, "
          "detection FROM parts WHERE part_id = ?")));
  SqlStatement& stmt = *stmt_rows;
  ISODEX_RETURN_IF_ERROR(stmt.BindText(1, part_id));
  ISODEX_ASSIGN_OR_RETURN(bool row, stmt.Step());
  if (!row) return absl::NotFoundError(absl::StrCat("no part '", part_id, "'"));
  PartRecord rec;
  rec.part_id = part_id;
  Reader r(stmt);
  const int64_t key = r.Int();
  rec.source_path = r.Text();
  ModelInfo& m = rec.model;
  m.path = r.Text();
  rec.sha256 = r.Text();
  m.format = static_cast<ModelFormat>(r.Int());
  m.source_unit = r.Text();
  m.unit_to_mm = r.Double();
  m.bbox = r.Box();
  m.diagonal = r.Double();
  m.area = r.Double();
  m.centroid = r.Vec();
  rec.detector_version = r.Text();
  rec.indexed_at_unix = r.Int();
  const std::string status = r.Text();
  if (!ParsePartStatus(status, &rec.status))
    return absl::DataLossError(
        absl::StrCat("part '", part_id, "' has unknown status '", status, "'"));
  rec.error = r.Text();
  Detection& d = rec.detection;
  d.net_points = static_cast<int32_t>(r.Int());
  d.pairing_points = static_cast<int32_t>(r.Int());
  d.spacing = r.Double();
  d.seed = static_cast<uint64_t>(r.Int());
  d.timings.read_ms = r.Double();
  d.timings.sample_ms = r.Double();
  d.timings.pair_ms = r.Double();
  d.timings.cluster_ms = r.Double();
  d.timings.validate_ms = r.Double();
  d.timings.total_ms = r.Double();
  const std::string_view adjacency = r.Blob();
  const int32_t face_dims = static_cast<int32_t>(r.Int());
  const int64_t global_dims = r.Int();
  if (global_dims > 0) {
    ISODEX_ASSIGN_OR_RETURN(rec.descriptors.global, DecodeFloats(r.Blob()));
    if (static_cast<int64_t>(rec.descriptors.global.size()) != global_dims)
      return absl::DataLossError(absl::StrCat(
          "part '", part_id, "': global descriptor of dimension ",
          rec.descriptors.global.size(), ", its row says ", global_dims));
  } else {
    r.Skip();
  }
  rec.signature_spacing = r.Double();
  std::vector<int64_t> counts;
  const bool part_blob = !r.IsNull();
  const std::string_view signatures = part_blob ? r.Blob() : std::string_view();
  if (!part_blob) r.Skip();
  if (!r.IsNull()) {  // schema v4: the faces in one blob, no face rows
    if (!adjacency.empty())
      return absl::DataLossError(absl::StrCat(
          "part '", part_id, "': adjacency stored both in its column and in the face table"));
    ISODEX_RETURN_IF_ERROR(ReadFaceTable(r.Blob(), key, face_dims, &rec, &counts));
  } else {
    r.Skip();
    ISODEX_ASSIGN_OR_RETURN(m.adjacency, DecodeAdjacency(adjacency));
    ISODEX_RETURN_IF_ERROR(ReadFaces(db, key, face_dims, &rec, &counts));
  }
  const bool detection_blob = !r.IsNull();
  const std::string_view detection = detection_blob ? r.Blob() : std::string_view();
  if (part_blob) ISODEX_RETURN_IF_ERROR(ReadPartSignatures(signatures, key, counts, &rec));
  if (detection_blob) {  // schema v4: no detection rows
    if (absl::Status s = DecodeDetectionBlob(detection, &d); !s.ok())
      return absl::DataLossError(absl::StrCat("part key ", key, ": ", s.message()));
  } else {
    ISODEX_RETURN_IF_ERROR(ReadDetection(db, key, &d));
  }
  // Everything that indexes or sizes anything later, range-checked.
  ISODEX_RETURN_IF_ERROR(CheckRecordRanges(rec));
  return rec;
}

absl::StatusOr<VectorChunk> ReadChunkRows(SqlConnection& db, VectorKind kind,
                                          int64_t key) {
  ISODEX_ASSIGN_OR_RETURN(
      std::unique_ptr<SqlStatement> part_rows,
      db.PrepareRows("SELECT signature_rows, signature_hash, global_dims, "
                 "global_hash, face_descriptor_rows, face_descriptor_hash, "
                 "global_descriptor, signatures, face_table FROM parts WHERE id = ?"));
  SqlStatement& part = *part_rows;
  ISODEX_RETURN_IF_ERROR(part.BindInt(1, key));
  ISODEX_ASSIGN_OR_RETURN(bool row, part.Step());
  if (!row) return absl::NotFoundError(absl::StrCat("no part with key ", key));
  ChunkStamp expected;
  expected.key = key;
  VectorChunk chunk;
  switch (kind) {
    case VectorKind::kSignature: {
      expected.rows = part.ColumnInt(0);
      expected.hash = IntToHash(part.ColumnInt(1));
      ISODEX_ASSIGN_OR_RETURN(
          std::unique_ptr<SqlStatement> faces_rows,
          db.PrepareRows("SELECT face_index, signatures FROM faces WHERE part = ? "
                     "AND signatures IS NOT NULL ORDER BY face_index"));
      SqlStatement& faces = *faces_rows;
      ISODEX_RETURN_IF_ERROR(faces.BindInt(1, key));
      std::vector<FaceSignatures> signatures;
      if (!part.ColumnIsNull(7)) {
        ISODEX_ASSIGN_OR_RETURN(signatures, DecodePartSignatures(part.ColumnBlob(7)));
      }
      while (true) {
        ISODEX_ASSIGN_OR_RETURN(bool face_row, faces.Step());
        if (!face_row) break;
        FaceSignatures f;
        f.face = static_cast<int32_t>(faces.ColumnInt(0));
        ISODEX_ASSIGN_OR_RETURN(f.points,
                                DecodeSignatures(faces.ColumnBlob(1)));
        signatures.push_back(std::move(f));
      }
      chunk = SignatureChunk(key, signatures);
      break;
    }
    case VectorKind::kGlobalDescriptor: {
      expected.rows = part.ColumnInt(2) > 0 ? 1 : 0;
      expected.hash = IntToHash(part.ColumnInt(3));
      PartDescriptors d;
      if (expected.rows > 0) {
        ISODEX_ASSIGN_OR_RETURN(d.global, DecodeFloats(part.ColumnBlob(6)));
      }
      chunk = GlobalDescriptorChunk(key, d);
      break;
    }
    case VectorKind::kFaceDescriptor: {
      expected.rows = part.ColumnInt(4);
      expected.hash = IntToHash(part.ColumnInt(5));
      PartDescriptors d;
      if (!part.ColumnIsNull(8)) {  // schema v4
        absl::StatusOr<FaceTable> t = DecodeFaceTable(part.ColumnBlob(8));
        if (!t.ok())
          return absl::DataLossError(
              absl::StrCat("part key ", key, ": ", t.status().message()));
        d.per_face = std::move(t->descriptors);
      } else if (expected.rows > 0) {
        ISODEX_ASSIGN_OR_RETURN(
            std::unique_ptr<SqlStatement> faces_rows,
            db.PrepareRows("SELECT descriptor FROM faces WHERE part = ? ORDER BY "
                       "face_index"));
        SqlStatement& faces = *faces_rows;
        ISODEX_RETURN_IF_ERROR(faces.BindInt(1, key));
        while (true) {
          ISODEX_ASSIGN_OR_RETURN(bool face_row, faces.Step());
          if (!face_row) break;
          ISODEX_ASSIGN_OR_RETURN(std::vector<float> v,
                                  DecodeFloats(faces.ColumnBlob(0)));
          d.per_face.push_back(std::move(v));
        }
      }
      chunk = FaceDescriptorChunk(key, d);
      break;
    }
  }
  const ChunkStamp got = StampOf(chunk);
  if (got != expected)
    return absl::DataLossError(absl::StrCat(
        "part key ", key, ": stored ", Sv(VectorKindName(kind)), " rows (",
        got.rows, " rows, hash ", got.hash, ") do not match their stamp (",
        expected.rows, " rows, hash ", expected.hash, ")"));
  return chunk;
}

}  // namespace isodex
