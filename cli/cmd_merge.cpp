// kiln merge DIR: the tiles of a `kiln bake --tile I/N` run assembled, finished and written as
// the untiled bake writes them (kiln/pipeline/tiles.h).
#include <cstdio>

#include "commands.h"
#include "kiln/pipeline/tiles.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct MergeArgs {
  std::string dir;
};
}  // namespace

Command add_merge(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<MergeArgs>();
  app.add_option("dir", args->dir, "The --out directory of the tiled bake (its tiles are in DIR/tiles/)")->required();
  return [args, &global] {
    MergedBake m = merge_tiles(args->dir, global.threads);
    for (const std::string& w : m.light ? m.light->warnings : m.bake.warnings) warn(w);
    if (global.quiet) return 0;
    size_t rays = 0;
    double seconds = 0;
    for (const TileReport& t : m.tiles) {
      rays += t.rays, seconds += t.seconds;
      if (global.verbose)
        std::printf("tile %d: rows %d..%d, %zu rays, %.3f s\n", t.tile.index, t.rows.begin, t.rows.end - 1, t.rays, t.seconds);
    }
    for (const WrittenFile& f : m.written)
      std::printf(f.note.empty() || f.note == "report" ? "wrote %s\n" : "wrote %s (%s)\n", f.path.string().c_str(), f.note.c_str());
    std::printf("merged %zu tiles: %zu rays, %.3f s of baking\n", m.tiles.size(), rays, seconds);
    if (global.verbose)
      std::printf("merge: read %.3f s, finish (pad, seams) %.3f s, write %.3f s\n", m.seconds_read, m.seconds_finish,
                  m.seconds_write);
    return 0;
  };
}

}  // namespace kiln::cli
