// The plan computed on geometry the baker already has (private to kiln_bake).
#pragma once

#include <vector>

#include "kiln/bake/plan.h"
#include "scene_geometry.h"

namespace kiln::detail {

// An emissive triangle (bound on its emission > 0, area > 0).
struct EmissiveTriangle {
  uint32_t object, triangle;
};
std::vector<EmissiveTriangle> emissive_triangles(const Scene& scene, const std::vector<ObjectGeometry>& geometry);

BakePlan plan_lighting(const Scene& scene, const LightBakeSettings& settings, const std::vector<ObjectGeometry>& geometry,
                       const std::vector<EmissiveTriangle>& emitters);

// `name` with every character other than [A-Za-z0-9_-] replaced by '_' ("light" when empty).
std::string file_safe_name(const std::string& name, const std::string& fallback);

// The light's illuminance factor of the environment or emission: zero means it adds nothing.
bool environment_has_power(const Environment& env);

// The box lies wholly outside the frustum of the light's projector (bake/src/projector.cpp);
// false without a projector.
bool outside_projector_frustum(const Light& light, const Bounds3& box);

}  // namespace kiln::detail
