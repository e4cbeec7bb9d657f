kiln_module(kiln_param)
target_link_libraries(kiln_param PUBLIC kiln_mesh PRIVATE TBB::tbb Eigen3::Eigen CGAL::CGAL)
if(KILN_SANITIZE)
  # CGAL 5.5's Eigen_sparse_matrix(rows, columns, ...) reads m_is_symmetric before assigning it
  # (CGAL/Eigen_sparse_matrix.h:94): UBSan's bool check fires inside CGAL, not in kiln.
  set_source_files_properties(src/cgal_parametrize.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=bool)
endif()
# LSCM's complex arithmetic: the products of finite values need no C99 Annex G rescue of
# infinities (GCC's __muldc3 call per multiplication); lscm() checks its result is finite.
set_source_files_properties(src/lscm.cpp PROPERTIES COMPILE_OPTIONS -fcx-limited-range)
