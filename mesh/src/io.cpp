// load_mesh / save_*: refuse what is not a readable file, dispatch by extension, then apply the
// checks and fix-ups every format shares.
#include "kiln/mesh/io.h"

#include <algorithm>
#include <cctype>
#include <system_error>

#include "formats.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/normals.h"

namespace kiln {

namespace {

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

void require_readable_file(const std::filesystem::path& path) {
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw Error(path.string() + ": no such file");
  if (std::filesystem::is_directory(status)) throw Error(path.string() + ": is a directory, not a mesh file");
  if (!std::filesystem::is_regular_file(status)) throw Error(path.string() + ": not a regular file");
  auto size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path.string() + ": cannot read: " + ec.message());
  if (size == 0) throw Error(path.string() + ": empty file");
}

void require_output_directory(const std::filesystem::path& path) {
  std::error_code ec;
  auto parent = path.parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw Error(path.string() + ": cannot write: directory " + parent.string() + " does not exist");
}

// Runs a writer on the temporary file, naming the real destination if it fails.
void write_via(const std::filesystem::path& path, const std::function<void(const std::filesystem::path&)>& write) {
  require_output_directory(path);
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    try {
      write(tmp);
    } catch (const Error& e) {
      throw Error(path.string() + ": cannot write (" + e.what() + ")");
    }
  });
}

}  // namespace

Model load_mesh(const std::filesystem::path& path, const LoadOptions& options) {
  require_readable_file(path);
  const std::string ext = lower_extension(path);
  Model model;
  if (ext == ".obj") {
    model = detail::load_obj(path);
  } else if (ext == ".ply" || ext == ".off" || ext == ".stl") {
    model = detail::load_openmesh(path);
  } else if (ext == ".gltf" || ext == ".glb") {
    model = detail::load_gltf(path);
  } else {
    throw Error(path.string() + ": unsupported mesh format '" + ext +
                "' (supported: .obj .ply .off .stl .gltf .glb)");
  }
  model.source = path;
  detail::check_model(model, path);
  model.objects_with_computed_normals = 0;
  if (options.compute_missing_normals) {
    for (Object& o : model.objects) {
      if (!o.normals.empty()) continue;
      compute_vertex_normals(o);
      ++model.objects_with_computed_normals;
    }
  }
  return model;
}

void save_obj(const Model& model, const std::filesystem::path& path) {
  write_via(path, [&](const std::filesystem::path& tmp) { detail::write_obj(model, tmp); });
}

void save_gltf(const Model& model, const std::filesystem::path& path, const GltfTextures& textures) {
  const std::string ext = lower_extension(path);
  if (ext != ".gltf" && ext != ".glb") throw Error(path.string() + ": glTF output needs a .gltf or .glb extension");
  require_output_directory(path);
  // write_gltf is atomic itself: a .gltf comes with a .bin whose name the .gltf refers to, so it
  // must see the final path, and writes each file through write_atomically.
  detail::write_gltf(model, path, textures);
}

void save_mesh(const Model& model, const std::filesystem::path& path, const GltfTextures& textures) {
  const std::string ext = lower_extension(path);
  if (ext == ".obj") save_obj(model, path);
  else if (ext == ".gltf" || ext == ".glb") save_gltf(model, path, textures);
  else throw Error(path.string() + ": cannot write '" + ext + "' meshes (supported: .obj .gltf .glb)");
}

}  // namespace kiln
