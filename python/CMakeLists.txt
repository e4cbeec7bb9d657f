# The Python module `kiln`: a pybind11 extension (_kiln) over the pipeline layer, plus a small
# pure-Python package (kiln/__init__.py). In the build tree the package is <build>/python/kiln/
# (import it with PYTHONPATH=<build>/python); installed, <prefix>/lib/python3/dist-packages/kiln/.
# The OpenImageIO image module (libkiln_image_oiio.so) sits beside the extension in both places:
# raster's module lookup tries the directory of the shared object holding kiln's code first.
option(KILN_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-dev, python3-numpy)" ON)
if(NOT KILN_BUILD_PYTHON)
  return()
endif()

if(NOT TARGET kiln_pipeline)
  message(WARNING "kiln: no kiln_pipeline target (add_subdirectory(python) must follow the modules): the Python module is skipped")
  return()
endif()

# Debian's interpreter: another python3 earlier on PATH (pyenv) may lack numpy.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development)
if(NOT Python3_FOUND)
  message(WARNING "kiln: Python 3 development files not found (python3-dev): the Python module is skipped")
  return()
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(WARNING "kiln: pybind11 not found (pybind11-dev): the Python module is skipped")
  return()
endif()

set(KILN_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/kiln)
set(KILN_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the kiln Python package, relative to the prefix")

# NO_EXTRAS: no LTO of the binding (it holds no hot code; kiln's libraries are not LTO-built either), a faster link.
pybind11_add_module(kiln_python MODULE NO_EXTRAS
  src/module.cpp src/convert.cpp src/model.cpp src/image.cpp src/param.cpp src/bake.cpp src/light.cpp)
target_include_directories(kiln_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(kiln_python PRIVATE kiln_pipeline kiln_options TBB::tbb)
# kiln's static libraries inside the extension bind locally: their symbols are not exported, so
# calls between them are direct (as in the kiln executable) instead of going through the PLT, and
# they cannot clash with another extension's.
target_link_options(kiln_python PRIVATE LINKER:--exclude-libs,ALL)
target_compile_definitions(kiln_python PRIVATE KILN_PROJECT_VERSION="${PROJECT_VERSION}")
set_target_properties(kiln_python PROPERTIES OUTPUT_NAME _kiln LIBRARY_OUTPUT_DIRECTORY ${KILN_PYTHON_PACKAGE_DIR})

# The pure-Python part and the image module, copied into the package directory whenever they change.
add_custom_command(OUTPUT ${KILN_PYTHON_PACKAGE_DIR}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/kiln/__init__.py
          ${KILN_PYTHON_PACKAGE_DIR}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/kiln/__init__.py
  COMMENT "kiln Python package: __init__.py")
add_custom_command(OUTPUT ${KILN_PYTHON_PACKAGE_DIR}/libkiln_image_oiio.so
  COMMAND ${CMAKE_COMMAND} -E copy_if_different $<TARGET_FILE:kiln_image_oiio>
          ${KILN_PYTHON_PACKAGE_DIR}/libkiln_image_oiio.so
  DEPENDS kiln_image_oiio
  COMMENT "kiln Python package: libkiln_image_oiio.so")
add_custom_target(kiln_python_files
  DEPENDS ${KILN_PYTHON_PACKAGE_DIR}/__init__.py ${KILN_PYTHON_PACKAGE_DIR}/libkiln_image_oiio.so)
add_dependencies(kiln_python kiln_python_files)

install(TARGETS kiln_python LIBRARY DESTINATION ${KILN_PYTHON_INSTALL_DIR}/kiln)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/kiln/__init__.py DESTINATION ${KILN_PYTHON_INSTALL_DIR}/kiln)
install(FILES $<TARGET_FILE:kiln_image_oiio> DESTINATION ${KILN_PYTHON_INSTALL_DIR}/kiln)

if(KILN_BUILD_TESTS)
  # The top-level enable_testing() comes after this directory; without this the test is not written.
  enable_testing()
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES TIMEOUT 900 ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};KILN_BINARY=$<TARGET_FILE:kiln>;KILN_TEST_DATA=${PROJECT_SOURCE_DIR}/tests/data;KILN_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
