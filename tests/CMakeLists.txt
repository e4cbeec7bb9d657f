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

# kiln submit and kiln batch through a real one-node Slurm on this machine (tests/slurm/): the
# fixture starts munged, slurmctld and slurmd as root and stops them afterwards, also after a
# failure. Without root or the slurm-wlm and munge packages the fixture fails saying so, and the
# tests with it; `ctest -LE slurm` runs the rest.
set(KILN_SLURM_ENV ${CMAKE_CURRENT_BINARY_DIR}/slurm.env)
add_test(NAME slurm_up COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_up.sh ${KILN_SLURM_ENV})
add_test(NAME slurm_down COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_down.sh ${KILN_SLURM_ENV})
set_tests_properties(slurm_up PROPERTIES FIXTURES_SETUP slurm LABELS slurm TIMEOUT 60)
set_tests_properties(slurm_down PROPERTIES FIXTURES_CLEANUP slurm LABELS slurm TIMEOUT 60)
foreach(check tiles batch cancel failure)
  add_test(NAME slurm_${check} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/farm_test.sh $<TARGET_FILE:kiln>
           ${KILN_SLURM_ENV} ${CMAKE_CURRENT_BINARY_DIR}/slurm-work ${check})
  # RESOURCE_LOCK: one at a time, so a check's timings and job states are its own.
  set_tests_properties(slurm_${check} PROPERTIES FIXTURES_REQUIRED slurm LABELS slurm TIMEOUT 180
                       RESOURCE_LOCK slurm FAIL_REGULAR_EXPRESSION "FAIL:")
endforeach()
