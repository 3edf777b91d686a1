# isodex_occt: everything that touches OpenCASCADE (reading models,
# evaluating surfaces, trimming, tessellation). It turns B-rep data into
# plain values. The shape builders of the evaluation are eval/models.
add_library(isodex_occt
  boundary_sampler.cc
  brep_model.cc
  sampler.cc
  tessellation.cc
)
target_include_directories(isodex_occt SYSTEM PUBLIC ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(isodex_occt
  PUBLIC isodex_core
  PUBLIC TKernel TKMath TKG2d TKG3d TKGeomBase TKBRep TKGeomAlgo TKTopAlgo
          TKShHealing TKXSBase TKSTEP TKIGES TKMesh)
