# Fuzz targets (libFuzzer). Configured only with -DKILN_FUZZ=ON and clang++: `make fuzz`.
foreach(ext obj ply off stl gltf glb)
  add_executable(fuzz_${ext} fuzz_mesh_loader.cpp)
  target_compile_definitions(fuzz_${ext} PRIVATE KILN_FUZZ_EXTENSION=".${ext}")
  target_link_libraries(fuzz_${ext} PRIVATE kiln_mesh kiln_options)
  target_compile_options(fuzz_${ext} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${ext} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(fuzz_scene fuzz_scene.cpp)
target_link_libraries(fuzz_scene PRIVATE kiln_bake kiln_mesh kiln_options)
target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_png fuzz_png.cpp)
target_link_libraries(fuzz_png PRIVATE kiln_raster kiln_mesh kiln_options)
target_compile_options(fuzz_png PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_png PRIVATE -fsanitize=fuzzer)
