# The commands as a library (the tests walk its parser), and the executable that runs them.
file(GLOB _cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM _cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(kiln_cli STATIC ${_cli_sources})
target_include_directories(kiln_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kiln_cli PUBLIC kiln_pipeline kiln_bake kiln_param kiln_raster kiln_mesh CLI11::CLI11
                      PRIVATE kiln_options nlohmann_json::nlohmann_json TBB::tbb)
add_executable(kiln main.cpp)
target_link_libraries(kiln PRIVATE kiln_cli kiln_options)
