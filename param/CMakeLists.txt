kiln_module(kiln_param)
target_link_libraries(kiln_param PUBLIC kiln_mesh PRIVATE TBB::tbb Eigen3::Eigen CGAL::CGAL)
