// The one translation unit that includes CGAL: builds a Surface_mesh for a chart and runs one
// of CGAL's Surface_mesh_parameterization methods on it (see cgal_parametrize.h).
#define CGAL_EIGEN3_ENABLED 1
#include "cgal_parametrize.h"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_parameterization/ARAP_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Discrete_authalic_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Discrete_conformal_map_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Error_code.h>
#include <CGAL/Surface_mesh_parameterization/LSCM_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/Mean_value_coordinates_parameterizer_3.h>
#include <CGAL/Surface_mesh_parameterization/parameterize.h>
// Not offered: CGAL 5.5's Iterative_authalic_parameterizer_3 hard-codes a debug switch that prints
// every iteration to stdout and writes last_solve.off into the working directory.

#include <cmath>

namespace kiln::detail {

namespace {
using Kernel = CGAL::Simple_cartesian<double>;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
using VertexIndex = Mesh::Vertex_index;
using Halfedge = boost::graph_traits<Mesh>::halfedge_descriptor;
namespace SMP = CGAL::Surface_mesh_parameterization;
}  // namespace

bool cgal_parametrize(const std::vector<Vec3>& positions, const std::vector<std::array<uint32_t, 3>>& triangles,
                      SolverMethod method, std::vector<Vec2>& uv, std::string& why) {
  Mesh mesh;
  mesh.reserve(Mesh::size_type(positions.size()), Mesh::size_type(triangles.size() * 3 / 2 + 3),
               Mesh::size_type(triangles.size()));
  std::vector<VertexIndex> vertices;
  vertices.reserve(positions.size());
  for (const Vec3& p : positions) vertices.push_back(mesh.add_vertex(Kernel::Point_3(p.x, p.y, p.z)));
  for (const auto& t : triangles)
    if (mesh.add_face(vertices[t[0]], vertices[t[1]], vertices[t[2]]) == Mesh::null_face()) {
      why = "chart is not manifold";
      return false;
    }
  Halfedge border = boost::graph_traits<Mesh>::null_halfedge();
  for (Halfedge h : mesh.halfedges())
    if (mesh.is_border(h)) {
      border = h;
      break;
    }
  if (border == boost::graph_traits<Mesh>::null_halfedge()) {
    why = "chart has no boundary";
    return false;
  }

  auto uvmap = mesh.add_property_map<VertexIndex, Kernel::Point_2>("v:uv").first;
  SMP::Error_code status = SMP::ERROR_WRONG_PARAMETER;
  switch (method) {
    case SolverMethod::LSCM:
      status = SMP::parameterize(mesh, SMP::LSCM_parameterizer_3<Mesh>(), border, uvmap);
      break;
    case SolverMethod::ARAP:
      status = SMP::parameterize(mesh, SMP::ARAP_parameterizer_3<Mesh>(), border, uvmap);
      break;
    case SolverMethod::Conformal:
      status = SMP::parameterize(mesh, SMP::Discrete_conformal_map_parameterizer_3<Mesh>(), border, uvmap);
      break;
    case SolverMethod::Authalic:
      status = SMP::parameterize(mesh, SMP::Discrete_authalic_parameterizer_3<Mesh>(), border, uvmap);
      break;
    case SolverMethod::MeanValue:
      status = SMP::parameterize(mesh, SMP::Mean_value_coordinates_parameterizer_3<Mesh>(), border, uvmap);
      break;
  }
  if (status != SMP::OK) {
    why = SMP::get_error_message(status);
    return false;
  }
  uv.resize(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    const Kernel::Point_2& p = uvmap[vertices[i]];
    uv[i] = {p.x(), p.y()};
    if (!std::isfinite(uv[i].x) || !std::isfinite(uv[i].y)) {
      why = "solver produced non-finite UVs";
      return false;
    }
  }
  return true;
}

}  // namespace kiln::detail
