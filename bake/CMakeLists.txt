kiln_module(kiln_bake)
target_link_libraries(kiln_bake PUBLIC kiln_raster kiln_mesh PRIVATE embree TBB::tbb nlohmann_json::nlohmann_json Eigen3::Eigen)  # Eigen: the FFT of reaction_diffusion.cpp
