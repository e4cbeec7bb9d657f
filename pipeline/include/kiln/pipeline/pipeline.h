// The pipeline layer: what a kiln run decides above param and bake (UV sets, outputs, reports,
// the baked glTF), map comparison and regression cases. `kiln` (cli/) and the Python module only
// call it.
#pragma once

#include "kiln/pipeline/compare.h"
#include "kiln/pipeline/geometry_bake.h"
#include "kiln/pipeline/html_report.h"
#include "kiln/pipeline/light_bake.h"
#include "kiln/pipeline/outputs.h"
#include "kiln/pipeline/param.h"
#include "kiln/pipeline/test_cases.h"
#include "kiln/pipeline/texture_sets.h"
#include "kiln/pipeline/tiles.h"
