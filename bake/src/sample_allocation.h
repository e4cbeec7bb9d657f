// How many samples texels get when a bake aims at an error rather than a count (private to
// kiln_bake): AO (occlusion_maps.cpp) and light maps (light_baker.cpp) share these rules.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace kiln::detail {

// Per texel of a width x height image, the largest of `values` over its 3x3 neighbourhood,
// counting only texels where `has` is set (others get 0). Judging a texel by its neighbours
// keeps one whose few pilot samples happened to agree from stopping with a biased value.
std::vector<float> neighbourhood_max(const std::vector<float>& values, const std::vector<uint8_t>& has, int width,
                                     int height);

// --target-error: per texel the smallest power of two n (from min_n up to max_n) with
// sqrt(var / n) below the target. Powers of two are the fully stratified prefixes of the
// scrambled Sobol sequence.
std::vector<int> rays_for_texel_error(const std::vector<float>& var, const std::vector<uint8_t>& has, double target,
                                      int min_n, int max_n);

// --target-rmse: the counts that bring the map's estimated RMS error sqrt(mean(var / n)) over
// the texels with `has` below the target with the fewest samples (Neyman allocation, see the
// definition). var is a per-sample variance (absolute or relative, as the target is). With
// `floor`, no texel's count is below its floor (the samples it already has). With `judged`,
// the counts are shaped by var but their constant is the smallest that meets the target by
// the variances in `judged` (the texels' own, by which the result's estimate will be made).
std::vector<int> rays_for_map_error(const std::vector<float>& var, const std::vector<uint8_t>& has, double target,
                                    int min_n, int max_n, const std::vector<int>* floor = nullptr,
                                    const std::vector<float>* judged = nullptr);

// --target-rmse judged by two halves of every texel's samples: the counts of the next pass. var is
// each texel's per-sample variance (shape_var the same, the largest of its 3x3 neighbourhood,
// which shapes the counts), passes the (samples per texel on average, the halves' error) so far,
// taken the samples each texel has. The variances predict an error falling as 1/sqrt(n); the
// halves' error falls faster for stratified samples, as n^-a with a measured from the last two
// passes (in [1/2, 1]), and is kappa times the variances' estimate e_var now: the counts are
// the Neyman allocation whose predicted error, corrected by kappa (n / n_now)^(1/2 - a), meets
// the goal.
std::vector<int> counts_for_halves_target(const std::vector<float>& var, const std::vector<float>& shape_var,
                                          const std::vector<uint8_t>& has, double goal, int min_n, int max_n,
                                          const std::vector<int>& taken,
                                          const std::vector<std::pair<double, double>>& passes, double e_var);

// --target-rmse with --denoise: the total samples per texel (both halves) for the next round,
// from the rounds so far, each (samples, estimated error after denoising). The error is taken
// to fall as n^-a: a = 1/2 from one round (the filter's own noise), from the last two rounds
// otherwise (a denoiser widens its filter where it sees more noise, so its error falls more
// slowly than 1/sqrt(n)). At least 1.25 times the last round, at most 8 times it after one
// round (16 after more), at most max_n, even.
int next_round_samples(const std::vector<std::pair<int, double>>& rounds, double target, int max_n);

}  // namespace kiln::detail
