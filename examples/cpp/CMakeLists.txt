# A program using the installed kiln package:
#   cmake -S examples/cpp -B build-example -DCMAKE_PREFIX_PATH=<kiln's install prefix>
#   cmake --build build-example && build-example/bake_example MESH OUT_DIR
cmake_minimum_required(VERSION 3.22)
project(kiln_example LANGUAGES CXX)

find_package(kiln CONFIG REQUIRED)

add_executable(bake_example main.cpp)
target_link_libraries(bake_example PRIVATE kiln::kiln)
