// kiln view: the 3D viewer (kiln/pipeline/viewer.h) of a glTF kiln wrote, as one offline HTML page.
#include <cstdio>

#include "commands.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/viewer.h"

namespace kiln::cli {

namespace {
struct ViewArgs {
  std::string gltf, html;
  double max_mib = 32;
};
}  // namespace

Command add_view(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<ViewArgs>();
  app.add_option("gltf", args->gltf, "The glTF asset (.glb or .gltf) to show")->required();
  app.add_option("--html", args->html, "Output page (default: the asset's path with .html)");
  app.add_option("--max-embed-mib", args->max_mib, "Leave the model out of the page (with a message) above this size (default 32)")
      ->check(CLI::PositiveNumber);
  return [args, &global] {
    std::filesystem::path in = args->gltf;
    std::filesystem::path out = args->html.empty() ? std::filesystem::path(in).replace_extension(".html") : std::filesystem::path(args->html);
    if (out == in) throw kiln::Error(out.string() + ": the page would overwrite the asset (give --html)");
    ViewerOptions options;
    options.max_embedded_bytes = size_t(args->max_mib * 1024 * 1024);
    std::vector<ViewerModel> models{read_viewer_model(in, in.filename().string())};
    std::string page = viewer_page(models, options, in.filename().string() + " - kiln view");
    write_text_atomically(out, page, "viewer page");
    if (!viewer_available())
      std::fprintf(stderr, "kiln: warning: built without three.js (libjs-three): the page shows a message instead of the model\n");
    if (models[0].glb.size() > options.max_embedded_bytes)
      std::fprintf(stderr, "kiln: warning: %s is over the %.0f MiB embedding limit: the page shows a message instead of the model\n",
                   in.string().c_str(), args->max_mib);
    if (!global.quiet) std::printf("wrote %s\n", out.string().c_str());
    return 0;
  };
}

}  // namespace kiln::cli
