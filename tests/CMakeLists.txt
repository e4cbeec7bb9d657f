find_package(GTest REQUIRED)
include(GoogleTest)
set(KILN_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)

# One GoogleTest binary per module: tests/<module>/*.cpp -> <module>_tests.
function(kiln_test_suite module)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _sources)
    return()
  endif()
  add_executable(${module}_tests ${_sources} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp)
  target_include_directories(${module}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  target_link_libraries(${module}_tests PRIVATE ${ARGN} kiln_options GTest::gtest GTest::gtest_main TBB::tbb)
  target_compile_definitions(${module}_tests PRIVATE
    KILN_TEST_DATA="${KILN_TEST_DATA}" KILN_BINARY="$<TARGET_FILE:kiln>")
  add_dependencies(${module}_tests kiln)
  gtest_discover_tests(${module}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

kiln_test_suite(mesh kiln_mesh)
kiln_test_suite(param kiln_param kiln_raster kiln_mesh)
kiln_test_suite(raster kiln_raster kiln_mesh)
kiln_test_suite(bake kiln_bake kiln_param kiln_raster kiln_mesh)
kiln_test_suite(cli kiln_cli kiln_bake kiln_param kiln_raster kiln_mesh)
kiln_test_suite(pipeline kiln_pipeline kiln_bake kiln_param kiln_raster kiln_mesh)

# Regression bakes on reference meshes: `kiln test` runs regression/cases.json and compares every
# map with its reference image in regression/references/<case>/ (`make bless` rewrites them);
# failures' heat maps go to regression-failures/, the JUnit report to regression.xml.
add_test(NAME regression COMMAND kiln test ${CMAKE_CURRENT_SOURCE_DIR}/regression/cases.json --jobs 2
         --out ${CMAKE_CURRENT_BINARY_DIR}/regression-failures --junit ${CMAKE_CURRENT_BINARY_DIR}/regression.xml)
set_tests_properties(regression PROPERTIES TIMEOUT 600)
