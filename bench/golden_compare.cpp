// Full-size comparison with Blender 3.4's bakes of the golden bunny pair (tests/data/golden):
// tangent- and object-space normal maps (mean and 99th-percentile angle over the UV mask) and AO
// (RMSE against the 1024-sample reference), with the time of each bake.
//
//   golden_compare [SIZE=1024] [AO_SAMPLES=256 | e<TARGET_ERROR>] [--max-samples N] [--no-ao]
//                  [--supersample N] [--obj]
//   golden_compare --ao-image AO.png     (RMSE of a 1024² AO bake, kiln's or Blender's, and exit)
// Below 1024 the references are 2x2-box downsampled; --supersample 4 matches that filter.
// The test suite runs the same comparison at 512^2 against 2x2-downsampled references.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "../tests/bake/golden_metrics.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/io.h"

using namespace kiln;

int main(int argc, char** argv) {
  int size = 1024, samples = 256, max_samples = 1024, supersample = 1;
  double target = 0;
  bool ao = true;
  std::string low_file = "bunny_low.glb";
  std::string ao_image;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--no-ao") ao = false;
    else if (a == "--ao-image" && i + 1 < argc) ao_image = argv[++i];
    else if (a == "--max-samples" && i + 1 < argc) max_samples = std::atoi(argv[++i]);
    else if (a == "--obj") low_file = "bunny_low.obj";
    else if (a == "--supersample" && i + 1 < argc) supersample = std::atoi(argv[++i]);
    else if (a[0] == 'e') target = std::atof(a.c_str() + 1);
    else if (i == 1) size = std::atoi(a.c_str());
    else samples = std::atoi(a.c_str());
  }
  const std::filesystem::path data = KILN_TEST_DATA;
  try {
    if (!ao_image.empty()) {
      // Blender's PNGs are untagged 16-bit data (read raw); kiln's say they are linear.
      Image img = read_image(ao_image);
      if (img.color_space == ColorSpace::sRGB) img = golden::raw_values(img);
      Image mask = golden::raw_values(read_image(data / "golden/bunny_low_uvmask_1024.png"));
      Image ref = golden::raw_values(read_image(data / "golden/bunny_ao_high_to_low_1024spp_1024.png"));
      if (img.channels > 1) {  // Blender writes RGBA: keep the first channel
        Image grey(img.width, img.height, 1);
        for (size_t i = 0; i < grey.pixels.size(); ++i) grey.pixels[i] = img.pixels[i * img.channels];
        img = grey;
      }
      std::printf("%s: RMSE %.5f (mean difference %+.5f) vs Blender 1024 spp\n", ao_image.c_str(),
                  golden::rmse(img, ref, mask), golden::mean_difference(img, ref, mask));
      return 0;
    }
    auto t0 = std::chrono::steady_clock::now();
    Model low = load_mesh(data / "golden" / low_file);
    Model high = load_mesh(data / "meshes/stanford-bunny.obj");
    double t_load = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Image mask = golden::raw_values(read_image(data / "golden/bunny_low_uvmask_1024.png"));
    Image ref_t = golden::raw_values(read_image(data / "golden/bunny_normal_tangent_1024.png"));
    Image ref_o = golden::raw_values(read_image(data / "golden/bunny_normal_object_1024.png"));
    Image ref_ao = golden::raw_values(read_image(data / "golden/bunny_ao_high_to_low_1024spp_1024.png"));
    for (int s = 1024; s > size; s /= 2) {
      mask = golden::downsample_mask2(mask);
      ref_t = golden::downsample2(ref_t), ref_o = golden::downsample2(ref_o), ref_ao = golden::downsample2(ref_ao);
    }
    BakeSettings st;
    st.width = st.height = size;
    st.supersample = supersample;
    st.high = &high;
    st.rays.mode = RayMode::Extrusion;
    st.rays.extrusion = 0.005;
    st.rays.max_distance = 0.01;
    st.maps = {MapKind::Normal, MapKind::NormalObject};
    t0 = std::chrono::steady_clock::now();
    BakeResult r = bake(low, st);
    double t_normal = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    auto at = golden::normal_angles(r.maps[0].image, ref_t, mask);
    auto ao_ = golden::normal_angles(r.maps[1].image, ref_o, mask);
    std::printf("load %.2f s; normal+normal-object %dx%d bake %.2f s (%zu missed texels)\n", t_load, size, size, t_normal,
                r.missed_texels);
    std::printf("normal (tangent): mean %.3f deg, p99 %.3f deg, max %.1f deg over %zu texels\n", at.mean, at.p99, at.max,
                at.texels);
    std::printf("normal-object:    mean %.3f deg, p99 %.3f deg, max %.1f deg\n", ao_.mean, ao_.p99, ao_.max);
    if (ao) {
      st.maps = {MapKind::Ao};
      st.occlusion.distance = 0.05;
      st.occlusion.samples = samples;
      st.occlusion.target_error = target;
      st.occlusion.max_samples = max_samples;
      t0 = std::chrono::steady_clock::now();
      BakeResult ra = bake(low, st);
      double t_ao = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const MapStats& s = ra.stats[0];
      if (const char* dump = std::getenv("GOLDEN_DUMP")) write_image(ra.maps[0].image, std::string(dump) + "/ao.exr");
      std::printf("ao: %s %g: RMSE %.5f (mean difference %+.5f) vs Blender 1024 spp; spp mean %.1f max %d; %.2f s (%.2f Mrays/s); est. error %.5f\n",
                  target > 0 ? "target error" : "samples", target > 0 ? target : double(samples),
                  golden::rmse(ra.maps[0].image, ref_ao, mask), golden::mean_difference(ra.maps[0].image, ref_ao, mask), s.samples_mean, s.samples_max, t_ao,
                  s.rays_per_second * 1e-6, s.rms_error);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "golden_compare: %s\n", e.what());
    return 1;
  }
  return 0;
}
