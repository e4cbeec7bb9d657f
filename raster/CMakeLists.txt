kiln_module(kiln_raster)
target_link_libraries(kiln_raster PUBLIC kiln_mesh PRIVATE PNG::PNG ${CMAKE_DL_LIBS} TBB::tbb Eigen3::Eigen)  # Eigen: the FFT of synth.cpp
target_link_libraries(kiln_raster PRIVATE nanoflann::nanoflann Eigen3::Eigen)  # synth_exemplar.cpp: k-d tree and PCA
target_include_directories(kiln_raster PRIVATE ${ISAL_INCLUDE_DIR})
target_link_libraries(kiln_raster PRIVATE ${ISAL_LIBRARY})  # image_png.cpp: the deflate

# Every image format but PNG goes through OpenImageIO in a module loaded on first use
# (src/image_module.h says why); the build's copy sits beside the executables.
add_library(kiln_image_oiio MODULE oiio/image_oiio.cpp)
target_include_directories(kiln_image_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src
                           ${PROJECT_SOURCE_DIR}/mesh/include)
target_link_libraries(kiln_image_oiio PRIVATE PkgConfig::OIIO kiln_options)
set_target_properties(kiln_image_oiio PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin
                      CXX_VISIBILITY_PRESET hidden)
add_dependencies(kiln_raster kiln_image_oiio)
target_compile_definitions(kiln_raster PRIVATE KILN_IMAGE_MODULE_PATH="$<TARGET_FILE:kiln_image_oiio>")
# Installed, the module is <libdir>/kiln/libkiln_image_oiio.so (cmake/KilnPackage.cmake); the
# lookup knows it relative to the file holding kiln's code: from <libdir> (libkiln.so) and from
# <bindir> (the kiln executable), whatever prefix the install chose.
file(RELATIVE_PATH _kiln_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
target_compile_definitions(kiln_raster PRIVATE KILN_IMAGE_MODULE_SUBDIR="kiln"
                           KILN_BIN_TO_LIBDIR="${_kiln_bin_to_lib}")
