file(GLOB _cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(kiln ${_cli_sources})
target_link_libraries(kiln PRIVATE kiln_pipeline kiln_bake kiln_param kiln_raster kiln_mesh kiln_options CLI11::CLI11 nlohmann_json::nlohmann_json)
