// Where a run's files go. Every file is written under a temporary name and renamed, and nothing
// is written before the bake has finished, so a failed or cancelled run leaves no file.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace kiln {

struct OutputOptions {
  std::filesystem::path dir;           // maps as dir/<map><ext>; created when missing
  std::optional<std::string> format;   // "png" | "exr" | "tif": every map in this format
  std::filesystem::path report;        // the JSON report ("" = none)
  std::filesystem::path gltf;          // .glb/.gltf of the low mesh with its maps attached ("" = none)
  // Geometry bakes with an ao map: also dir/orm.png (R occlusion, G roughness, B metallic),
  // attached to the glTF as occlusionTexture and metallicRoughnessTexture.
  bool pack_orm = false;
};

// One file a run wrote, and what it is (for the CLI's "wrote ..." lines).
struct WrittenFile {
  std::filesystem::path path;
  std::string note;  // "" for a map; else what the file holds
};

// Checks that `dir` can be an output directory (absent, or a directory); throws kiln::Error
// naming it otherwise. Runs check this before they bake, so a long bake does not end in a
// failure to write.
void check_output_dir(const std::filesystem::path& dir);

}  // namespace kiln
