# The pipeline layer: what a run decides (UV sets, outputs, reports, the baked glTF), above
# param and bake. The CLI and the Python module only call it.
kiln_module(kiln_pipeline)
target_link_libraries(kiln_pipeline PUBLIC kiln_bake kiln_param kiln_raster kiln_mesh PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
# xxHash for kiln batch's stamps (farm.cpp).
target_include_directories(kiln_pipeline PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(kiln_pipeline PRIVATE ${XXHASH_LIBRARY})

# three.js for the glTF viewer (viewer.cpp), generated at configure time.
include(${PROJECT_SOURCE_DIR}/cmake/KilnViewerScripts.cmake)
kiln_generate_viewer_scripts(${CMAKE_CURRENT_BINARY_DIR}/viewer_scripts.cpp)
target_sources(kiln_pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/viewer_scripts.cpp)
