kiln_module(kiln_raster)
target_link_libraries(kiln_raster PUBLIC kiln_mesh PRIVATE PkgConfig::OIIO TBB::tbb)
