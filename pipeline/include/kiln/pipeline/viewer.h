// The 3D viewer of a baked glTF asset: one self-contained HTML page (three.js, its orbit
// controls and glTF loader, and the model itself embedded; nothing is fetched, so it opens
// offline). Used by `kiln view` and the HTML bake report.
//
// Toggles, shown only for the maps the model's materials have: "normal map" (normalTexture),
// "AO" (occlusionTexture), "light map" (MOZ_lightmap). A URL hash such as `#normal=off&ao=off`
// sets them at load (also `lightmap=off`).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace kiln {

struct ViewerModel {
  std::string label;          // shown above the model's canvas ("baked", "high", ...)
  std::vector<uint8_t> glb;   // a binary glTF (.glb), or glTF JSON with data: URIs only
};

// A glTF file kiln wrote as a model for the viewer: a .glb as it is; a .gltf with its external
// buffers and images read and inlined as data: URIs (so the page fetches nothing). Throws
// kiln::Error naming the file when it cannot be read or is not a glTF.
ViewerModel read_viewer_model(const std::filesystem::path& file, const std::string& label);

struct ViewerOptions {
  // Models whose .glb is larger are left out of the page, with a message in their place.
  size_t max_embedded_bytes = size_t(32) << 20;
};

// True when three.js was found at configure time (Debian libjs-three); without it the viewer
// sections show a message instead of the model.
bool viewer_available();

// The <script> tags with three.js, OrbitControls, GLTFLoader and kiln's viewer code: once per
// page, before any viewer_section.
std::string viewer_scripts();

// A <div> with the toggles and one canvas per model, and the <script> that loads them: the first
// model is the baked asset; a second (the high) is shown side by side, its camera linked. Any
// number of sections may be on one page.
std::string viewer_section(const std::vector<ViewerModel>& models, const ViewerOptions& options = {});

// A whole HTML document: viewer_scripts() and one viewer_section, titled `title`.
std::string viewer_page(const std::vector<ViewerModel>& models, const ViewerOptions& options,
                        const std::string& title);

}  // namespace kiln
