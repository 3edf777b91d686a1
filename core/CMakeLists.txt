# isodex_core: pure computation over plain value types (Eigen, std).
add_library(isodex_core
  clustering.cc
  mean_shift.cc
  spectral_clustering.cc
  spectral_graph.cc
  spectral_eigen.cc
  spectral_split.cc
  spectral_merge.cc
  kmeans.cc
  isometry.cc
  detect.cc
  sample_net.cc
  model_info.cc
  orientation.cc
  pairing.cc
  point_grid.cc
  signature.cc
  votes.cc
  boundary_votes.cc
  face_hypotheses.cc
  detection.cc
  validation.cc
  patch_pair.cc
  growth.cc
  surface_icp.cc
  rigid_fit.cc
  part_symmetry.cc
  symmetry_groups.cc
  descriptors.cc
  part_alignment.cc
  model_match.cc
  face_votes.cc
  face_seeds.cc
  symmetry_completion.cc
)
target_include_directories(isodex_core PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(isodex_core SYSTEM PRIVATE ${FLANN_INCLUDE_DIR})
target_link_libraries(isodex_core
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings
  PRIVATE ${LZ4_LIBRARY} Spectra::Spectra)

add_subdirectory(occt)
