# The installed package and add_subdirectory(kiln), each tried the way a consumer would (run.sh).
# Neither rebuilds kiln: `package` installs the existing build into a temporary prefix.
foreach(mode package subdirectory)
  add_test(NAME install_${mode}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${mode} ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                   ${CMAKE_CXX_COMPILER})
  set_tests_properties(install_${mode} PROPERTIES TIMEOUT 900)
endforeach()
