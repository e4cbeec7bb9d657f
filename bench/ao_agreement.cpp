// Per-texel agreement of grey maps (AO) with a reference bake, split into chart-border texels
// and the inside (golden::split_border), for any tool's output: kiln's or Blender's.
//
//   ao_agreement [--worst N] [--exclude MISS] REFERENCE.png MASK.png MAP [MAP...]
//
// Each MAP line: RMSE over all, inside and border texels, the mean difference, and the share of
// texels off by more than 0.05; mean_b is the mean difference on border texels. --worst N also
// lists each map's N texels farthest from the reference (x, y counted from the top row).
// --exclude MISS drops the texels where MISS (kiln's miss map) is above 0.5: texels no primary
// ray found the high at, which kiln fills from neighbours and Cycles leaves black. Blender's PNGs are untagged data (read raw); kiln's say linear.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "../tests/bake/golden_metrics.h"

using namespace kiln;

namespace {
Image load(const std::string& path) {
  Image img = read_image(path);
  if (img.color_space == ColorSpace::sRGB) img = golden::raw_values(img);
  return golden::first_channel(img);
}

void print_worst(const Image& img, const Image& ref, const golden::MaskParts& parts, size_t n) {
  struct Texel {
    int x, y;
    double d;
  };
  std::vector<Texel> all;
  for (int y = 0; y < ref.height; ++y)
    for (int x = 0; x < ref.width; ++x)
      if (parts.inside.at(x, y)[0] > 0.5f || parts.border.at(x, y)[0] > 0.5f)
        all.push_back({x, y, double(img.at(x, y)[0]) - ref.at(x, y)[0]});
  n = std::min(n, all.size());
  std::partial_sort(all.begin(), all.begin() + n, all.end(),
                    [](const Texel& a, const Texel& b) { return std::abs(a.d) > std::abs(b.d); });
  for (size_t i = 0; i < n; ++i)
    std::printf("  (%d, %d) %s: %.4f against %.4f\n", all[i].x, all[i].y,
                parts.border.at(all[i].x, all[i].y)[0] > 0.5f ? "border" : "inside", img.at(all[i].x, all[i].y)[0],
                ref.at(all[i].x, all[i].y)[0]);
}
}  // namespace

int main(int argc, char** argv) {
  size_t worst = 0;
  std::string exclude;
  while (argc > 2 && (std::string(argv[1]) == "--worst" || std::string(argv[1]) == "--exclude")) {
    if (std::string(argv[1]) == "--worst") worst = size_t(std::atol(argv[2]));
    else exclude = argv[2];
    argc -= 2, argv += 2;
  }
  if (argc < 4) {
    std::fprintf(stderr, "usage: ao_agreement [--worst N] [--exclude MISS] REFERENCE.png MASK.png MAP [MAP...]\n");
    return 2;
  }
  try {
    const Image ref = load(argv[1]);
    Image mask = load(argv[2]);
    if (!exclude.empty()) {
      const Image miss = load(exclude);
      for (int y = 0; y < mask.height; ++y)
        for (int x = 0; x < mask.width; ++x)
          if (miss.at(x, y)[0] > 0.5f) mask.at(x, y)[0] = 0;
    }
    const golden::MaskParts parts = golden::split_border(mask);
    std::printf("%-48s %8s %8s %8s %9s %9s %7s\n", "map", "rmse", "inside", "border", "mean", "mean_b", ">0.05");
    for (int i = 3; i < argc; ++i) {
      const Image img = load(argv[i]);
      if (img.width != ref.width || img.height != ref.height) {
        std::fprintf(stderr, "ao_agreement: %s is %dx%d, the reference %dx%d\n", argv[i], img.width, img.height,
                     ref.width, ref.height);
        return 1;
      }
      std::printf("%-48s %8.5f %8.5f %8.5f %+9.5f %+9.5f %6.2f%%\n", argv[i], golden::rmse(img, ref, mask),
                  golden::rmse(img, ref, parts.inside), golden::rmse(img, ref, parts.border),
                  golden::mean_difference(img, ref, mask), golden::mean_difference(img, ref, parts.border),
                  100 * golden::share_off_by(img, ref, mask, 0.05));
      if (worst) print_worst(img, ref, parts, worst);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ao_agreement: %s\n", e.what());
    return 1;
  }
  return 0;
}
