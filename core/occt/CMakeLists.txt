# isodex_occt: everything that touches OpenCASCADE (reading models,
# evaluating surfaces, trimming). It turns B-rep data into plain values.
add_library(isodex_occt
  boundary_sampler.cc
  brep_model.cc
  mechanical_parts.cc
  part_families.cc
  sampler.cc
  shapes.cc
  tessellation.cc
  truth_scenes.cc
)
target_include_directories(isodex_occt SYSTEM PUBLIC ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(isodex_occt
  PUBLIC isodex_core nlohmann_json::nlohmann_json
  PUBLIC TKernel TKMath TKG2d TKG3d TKGeomBase TKBRep TKGeomAlgo TKTopAlgo
          TKShHealing TKPrim TKBO TKFillet TKXSBase TKSTEP TKIGES TKMesh)
