# Every dependency is a Debian 12 package (scripts/install-deps.sh installs them).
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
# NO_MODULE: CGAL ships a FindEigen3 module that would shadow Eigen's own config and its target.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(embree 3 REQUIRED)
find_package(CGAL REQUIRED)
# nanoflann: the k-d tree of exemplar synthesis (raster/src/synth_exemplar.cpp).
find_package(nanoflann REQUIRED)
find_package(PNG REQUIRED)
# OpenImageIO's CMake config names a missing /usr/include/opencv4; its pkg-config file is sound.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# xxHash (libxxhash-dev): the content hashes in kiln batch's stamps (pipeline/src/farm.cpp).
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
# ISA-L's igzip (libisal-dev): the PNG writer's deflate (raster/src/image_png.cpp says why).
find_path(ISAL_INCLUDE_DIR isa-l/igzip_lib.h REQUIRED)
find_library(ISAL_LIBRARY isal REQUIRED)
