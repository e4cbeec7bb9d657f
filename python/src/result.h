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

  // Every map with its key in BakeResult.maps: the map's name, or for the parts of a split bake
  // its file stem ("wood/normal.1002").
  std::vector<std::pair<std::string, const BakedMap*>> maps() const {
    std::vector<std::pair<std::string, const BakedMap*>> out;
    if (geometry)
      for (const MapFile& f : map_files(*geometry)) out.emplace_back(f.stem, f.map);
    else
      for (const BakedMap& m : light->result.maps) out.emplace_back(m.name, &m);
    return out;
  }
};

}  // namespace kiln::python
