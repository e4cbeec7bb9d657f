// Light leaking: receiver sample points that lie inside or under other geometry (the floor
// under a wall standing on it), found by short probe rays and moved out or discarded.
#pragma once

#include <cstddef>

#include "embree_scene.h"
#include "kiln/bake/plan.h"
#include "kiln/bake/scene.h"

namespace kiln::detail {

enum class LeakVerdict { Valid, Moved, Discarded };

// Probes the point p (geometric normal ng, unit, the receiver's front) with `rays` rays over the
// hemisphere of ng, each `distance` long. The point is inside when more probes hit back faces
// (of single-sided materials) than front faces. Mode Move pushes it out of the nearest back
// face along that face's normal projected onto the receiver's tangent plane (up to 3 times,
// each re-probed); Discard, or a move that fails, returns Discarded. `traced` counts the rays.
LeakVerdict fix_leak(const EmbreeScene& scene_rays, const Scene& scene, Vec3& p, Vec3 ng, double distance,
                     LeakMode mode, int rays, size_t& traced);

}  // namespace kiln::detail
