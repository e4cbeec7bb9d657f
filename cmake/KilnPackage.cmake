# The installed C++ package: <kiln/version.h>, <kiln/kiln.h>, the umbrella library libkiln.so,
# the kiln:: targets (also as aliases, for add_subdirectory), and the install and export rules
# behind find_package(kiln CONFIG). Included by the top-level CMakeLists.txt after the modules.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(KILN_GENERATED_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
# Where the OpenImageIO image module is installed, relative to the prefix (the lookup in
# raster/src/image.cpp knows it relative to the library directory: <libdir>/kiln/).
set(KILN_INSTALL_MODULEDIR ${CMAKE_INSTALL_LIBDIR}/kiln)
set(KILN_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/kiln)

# The modules' public headers are <module>/include/kiln/<module>/*.h; the include directory is
# the source tree's in a build and <prefix>/include once installed.
set(KILN_MODULES "")
foreach(module mesh param raster bake pipeline)
  if(TARGET kiln_${module})
    list(APPEND KILN_MODULES ${module})
  endif()
endforeach()
function(kiln_package_module module)
  set(target kiln_${module})
  set_property(TARGET ${target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
    "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/${module}/include>"
    "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  set_property(TARGET ${target} PROPERTY EXPORT_NAME ${module})
  if(NOT TARGET kiln::${module})
    add_library(kiln::${module} ALIAS ${target})
  endif()
endfunction()
foreach(module ${KILN_MODULES})
  kiln_package_module(${module})
endforeach()
# version.h is mesh's (kiln::version() is defined in mesh/src/version.cpp); kiln.h sits beside it.
target_include_directories(kiln_mesh PUBLIC $<BUILD_INTERFACE:${KILN_GENERATED_INCLUDE_DIR}>)

# <kiln/version.h> from the project version.
configure_file(${PROJECT_SOURCE_DIR}/mesh/include/kiln/version.h.in ${KILN_GENERATED_INCLUDE_DIR}/kiln/version.h @ONLY)

# <kiln/kiln.h>: every public header of every module, from a glob of the include trees, so a
# header added to a module (pipeline's are being written) is in it at the next configure.
set(_kiln_includes "")
foreach(module ${KILN_MODULES})
  file(GLOB_RECURSE _headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/${module}/include
       ${PROJECT_SOURCE_DIR}/${module}/include/kiln/*.h)
  list(SORT _headers)
  foreach(h ${_headers})
    string(APPEND _kiln_includes "#include \"${h}\"\n")
  endforeach()
endforeach()
set(KILN_HEADER_INCLUDES "${_kiln_includes}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/kiln.h.in ${KILN_GENERATED_INCLUDE_DIR}/kiln/kiln.h @ONLY)

# kiln::kiln, the umbrella: one shared library, libkiln.so, holding the objects of the five
# static module libraries. Why shared and not an INTERFACE target over the static libraries:
#  - the image module is found relative to the file that contains kiln's code (dladdr, see
#    raster/src/image.cpp). In a shared library that file is <prefix>/lib/libkiln.so wherever
#    the prefix was chosen at install time, and wherever the consumer's executable ends up; with
#    static libraries the code sits in the consumer's executable, which says nothing about where
#    kiln was installed;
#  - a consumer links one library; Embree, TBB, OpenMesh, CGAL, libpng stay libkiln.so's own
#    (PRIVATE) dependencies instead of entering every consumer's link line.
# The module libraries stay static for kiln's own executables and tests (as before), and are
# exported too (kiln::mesh, ...). Use either kiln::kiln or module targets in one program, not both.
add_library(kiln_shared SHARED)
foreach(module ${KILN_MODULES})
  target_sources(kiln_shared PRIVATE $<TARGET_OBJECTS:kiln_${module}>)
endforeach()
# The objects come from the lines above; linking the static libraries as well (dependents
# first) brings their third-party dependencies. No archive member is pulled in twice: the
# objects already define every symbol the archives hold.
target_include_directories(kiln_shared INTERFACE "$<BUILD_INTERFACE:${KILN_GENERATED_INCLUDE_DIR}>"
                           "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
set(_kiln_reversed ${KILN_MODULES})
list(REVERSE _kiln_reversed)
foreach(module ${_kiln_reversed})
  target_link_libraries(kiln_shared PRIVATE kiln_${module})
  target_include_directories(kiln_shared INTERFACE "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/${module}/include>")
endforeach()
target_compile_features(kiln_shared INTERFACE cxx_std_20)
set_target_properties(kiln_shared PROPERTIES
  OUTPUT_NAME kiln EXPORT_NAME kiln
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
add_dependencies(kiln_shared kiln_image_oiio)
# A sanitized libkiln.so needs the sanitizer runtimes in the program that loads it.
if(KILN_SANITIZE)
  target_link_options(kiln_shared INTERFACE -fsanitize=address,undefined)
endif()
add_library(kiln::kiln ALIAS kiln_shared)
foreach(module ${KILN_MODULES})
  target_compile_features(kiln_${module} INTERFACE cxx_std_20)
endforeach()

# Static consumers of kiln::raster have kiln's code in their own executable: their RUNPATH gets
# <prefix>/lib/kiln, where the last lookup (dlopen of the bare name) finds the image module.
# $<INSTALL_PREFIX> is the prefix the package is found in, so this follows the install.
target_link_options(kiln_raster INTERFACE "$<INSTALL_INTERFACE:LINKER:-rpath,$<INSTALL_PREFIX>/${KILN_INSTALL_MODULEDIR}>")

option(KILN_INSTALL "Generate kiln's install rules" ON)
if(KILN_INSTALL)
  foreach(module ${KILN_MODULES})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${module}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
            FILES_MATCHING PATTERN "*.h")
  endforeach()
  install(FILES ${KILN_GENERATED_INCLUDE_DIR}/kiln/version.h ${KILN_GENERATED_INCLUDE_DIR}/kiln/kiln.h
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/kiln)
  # kiln_options carries the sanitizer link flags of a KILN_SANITIZE build to static consumers.
  set_property(TARGET kiln_options PROPERTY EXPORT_NAME options)
  list(TRANSFORM KILN_MODULES PREPEND kiln_ OUTPUT_VARIABLE _kiln_module_targets)
  install(TARGETS kiln_shared ${_kiln_module_targets} kiln_options
          EXPORT kilnTargets
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(TARGETS kiln_image_oiio LIBRARY DESTINATION ${KILN_INSTALL_MODULEDIR})
  install(TARGETS kiln RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(EXPORT kilnTargets NAMESPACE kiln:: DESTINATION ${KILN_INSTALL_CMAKEDIR})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/kilnConfig.cmake.in
    ${PROJECT_BINARY_DIR}/kilnConfig.cmake INSTALL_DESTINATION ${KILN_INSTALL_CMAKEDIR}
    PATH_VARS CMAKE_INSTALL_INCLUDEDIR KILN_INSTALL_MODULEDIR)
  # 0.x: a minor version may break the API.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/kilnConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/kilnConfig.cmake ${PROJECT_BINARY_DIR}/kilnConfigVersion.cmake
          DESTINATION ${KILN_INSTALL_CMAKEDIR})
endif()
