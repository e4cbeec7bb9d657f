// Loads a mesh, gives it a UV atlas, bakes three maps into it and writes them:
//   bake_example MESH OUT_DIR
// Exits 1 when a map comes out empty (no covered texel), or on any kiln::Error.
#include <kiln/kiln.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s MESH OUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    kiln::Model model = kiln::load_mesh(argv[1]);

    kiln::AtlasOptions atlas;
    atlas.width = atlas.height = 256;
    kiln::AtlasReport uv = kiln::build_atlas(model, atlas);
    std::printf("kiln %s: %zu charts\n", kiln::version().c_str(), uv.charts);

    kiln::BakeSettings settings;
    settings.width = settings.height = 256;
    settings.maps = {kiln::MapKind::Position, kiln::MapKind::NormalObject, kiln::MapKind::Ao};
    settings.occlusion.samples = 16;
    kiln::BakeResult result = kiln::bake(model, settings);

    const std::filesystem::path out = argv[2];
    std::filesystem::create_directories(out);
    for (const kiln::BakedMap& map : result.maps) {
      const auto& px = map.image.pixels;
      if (std::none_of(px.begin(), px.end(), [](float v) { return v != 0.0f; })) {
        std::fprintf(stderr, "%s: empty map\n", map.name.c_str());
        return 1;
      }
      // Default formats: position.exr (float), normal-object.png, ao.png (16-bit).
      std::printf("wrote %s\n", kiln::write_map(map, out).string().c_str());
    }
    // Any kiln::Image goes to any format: EXR and TIFF through the OpenImageIO module.
    kiln::write_image(result.maps.back().image, out / "ao.tif", {kiln::PixelType::UInt16});
    std::printf("wrote %s\n", (out / "ao.tif").string().c_str());
  } catch (const kiln::Error& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
