#include "storage/vector_rows.h"

#include <cmath>
#include <cstring>

#include "storage/checksum.h"

namespace isodex {

std::string_view VectorKindName(VectorKind kind) {
  switch (kind) {
    case VectorKind::kSignature:
      return "signature";
    case VectorKind::kGlobalDescriptor:
      return "global_descriptor";
    case VectorKind::kFaceDescriptor:
      return "face_descriptor";
  }
  return "signature";
}

std::array<float, kSignatureDims> SignatureFeature(const StoredSignature& s) {
  return {static_cast<float>(std::asinh(s.k1 / kSignatureCurvatureFloor)),
          static_cast<float>(std::asinh(s.k2 / kSignatureCurvatureFloor))};
}

uint64_t VectorFeatureTag(VectorKind kind) {
  Fnv1a64 h;
  switch (kind) {
    case VectorKind::kSignature: {
      h.Update("isodex.signature.asinh_k1_k2/1");
      uint64_t bits;
      const double floor = kSignatureCurvatureFloor;
      std::memcpy(&bits, &floor, sizeof bits);
      h.UpdateU64(bits);
      break;
    }
    case VectorKind::kGlobalDescriptor:
      h.Update("isodex.descriptor.global/1");
      break;
    case VectorKind::kFaceDescriptor:
      h.Update("isodex.descriptor.face/1");
      break;
  }
  return h.value();
}

uint64_t ChunkHash(const VectorChunk& chunk) {
  Fnv1a64 h;
  const size_t dims = static_cast<size_t>(chunk.dims);
  for (size_t r = 0; r < chunk.ids.size(); ++r) {
    h.UpdateU32(RowLocal(chunk.ids[r]));
    for (size_t c = 0; c < dims; ++c) h.UpdateF32(chunk.values[r * dims + c]);
  }
  return h.value();
}

ChunkStamp StampOf(const VectorChunk& chunk) {
  return {chunk.key, ChunkHash(chunk), chunk.rows()};
}

uint64_t SourceChecksum(const std::vector<ChunkStamp>& stamps) {
  Fnv1a64 h;
  for (const ChunkStamp& s : stamps) {
    h.UpdateI64(s.key);
    h.UpdateU64(s.hash);
    h.UpdateI64(s.rows);
  }
  return h.value();
}

VectorChunk SignatureChunk(int64_t key,
                           const std::vector<FaceSignatures>& signatures) {
  VectorChunk chunk;
  chunk.key = key;
  chunk.dims = kSignatureDims;
  uint32_t local = 0;
  for (const FaceSignatures& face : signatures) {
    for (const StoredSignature& s : face.points) {
      if (!s.umbilic) {
        chunk.ids.push_back(MakeRowId(key, local));
        const auto f = SignatureFeature(s);
        chunk.values.insert(chunk.values.end(), f.begin(), f.end());
      }
      ++local;
    }
  }
  return chunk;
}

VectorChunk GlobalDescriptorChunk(int64_t key, const PartDescriptors& d) {
  VectorChunk chunk;
  chunk.key = key;
  chunk.dims = static_cast<int32_t>(d.global.size());
  if (!d.global.empty()) {
    chunk.ids.push_back(MakeRowId(key, 0));
    chunk.values = d.global;
  }
  return chunk;
}

VectorChunk FaceDescriptorChunk(int64_t key, const PartDescriptors& d) {
  VectorChunk chunk;
  chunk.key = key;
  chunk.dims =
      d.per_face.empty() ? 0 : static_cast<int32_t>(d.per_face.front().size());
  if (chunk.dims == 0) return chunk;
  for (size_t f = 0; f < d.per_face.size(); ++f) {
    chunk.ids.push_back(MakeRowId(key, static_cast<uint32_t>(f)));
    chunk.values.insert(chunk.values.end(), d.per_face[f].begin(),
                        d.per_face[f].end());
  }
  return chunk;
}

VectorChunk ChunkOf(VectorKind kind, int64_t key, const PartRecord& record) {
  switch (kind) {
    case VectorKind::kSignature:
      return SignatureChunk(key, record.signatures);
    case VectorKind::kGlobalDescriptor:
      return GlobalDescriptorChunk(key, record.descriptors);
    case VectorKind::kFaceDescriptor:
      return FaceDescriptorChunk(key, record.descriptors);
  }
  return {};
}

}  // namespace isodex
