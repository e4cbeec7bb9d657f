// kiln.BakeResult: a finished geometry or light bake, its maps viewed in place.
#pragma once

#include "common.h"
#include "kiln/pipeline/geometry_bake.h"
#include "kiln/pipeline/light_bake.h"

namespace kiln::python {

struct PyBakeResult {
  std::shared_ptr<const GeometryBake> geometry;  // one of the two
  std::shared_ptr<const LightBake> light;
  std::vector<std::string> warnings;             // the bake's, then what writing added
  int threads = 0;                               // as the bake ran: write() keeps to it

  const std::vector<BakedMap>& maps() const { return geometry ? geometry->result.maps : light->result.maps; }
};

}  // namespace kiln::python
