kiln_module(kiln_mesh)
target_link_libraries(kiln_mesh PRIVATE OpenMeshCore TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json TBB::tbb)
