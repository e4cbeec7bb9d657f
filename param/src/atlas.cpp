// The atlas pipeline (see atlas.h): gather, segment, flatten and validate each chart (splitting
// failures), scale every chart to one texel density, pack, write UVs, measure.
//
// Density: chart c is scaled by k_c with k_c^2 = sqrt(S_c / a_c), where a_c is its UV area and
// S_c = sum over its triangles of A3 * L2(T)^2 (metrics.h). This is the choice that minimizes
// the normalized L2 stretch of the whole atlas (Cauchy-Schwarz on (sum S_c / k_c^2)(sum a_c
// k_c^2)), and it leaves an isometric chart at 1 UV unit per world unit, so --texels-per-unit
// means what it says.
#include "kiln/param/atlas.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "atlas_mesh.h"
#include "chart.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/timer.h"
#include "pack.h"
#include "segment.h"

namespace kiln {

namespace {

using namespace detail;

SolverMethod solver_of(AtlasMethod m) {
  switch (m) {
    case AtlasMethod::ARAP: return SolverMethod::ARAP;
    case AtlasMethod::Conformal: return SolverMethod::Conformal;
    case AtlasMethod::Authalic: return SolverMethod::Authalic;
    case AtlasMethod::MeanValue: return SolverMethod::MeanValue;
    default: return SolverMethod::LSCM;
  }
}

// Box projection: the cube face (0..5 = +x -x +y -y +z -z) a normal points at.
int cube_face(Vec3 n) {
  double ax = std::fabs(n.x), ay = std::fabs(n.y), az = std::fabs(n.z);
  if (ax >= ay && ax >= az) return n.x >= 0 ? 0 : 1;
  if (ay >= az) return n.y >= 0 ? 2 : 3;
  return n.z >= 0 ? 4 : 5;
}

// Connected runs of faces on one cube face.
std::vector<std::vector<uint32_t>> box_segments(const AtlasMesh& mesh) {
  size_t n = mesh.face_count();
  std::vector<int> face(n);
  for (size_t f = 0; f < n; ++f) face[f] = cube_face(mesh.normal[f]);
  std::vector<uint8_t> done(n, 0);
  std::vector<std::vector<uint32_t>> charts;
  for (uint32_t s = 0; s < n; ++s) {
    if (done[s] || mesh.degenerate[s]) continue;
    std::vector<uint32_t> chart, stack = {s};
    done[s] = 1;
    while (!stack.empty()) {
      uint32_t f = stack.back();
      stack.pop_back();
      chart.push_back(f);
      for (int c = 0; c < 3; ++c) {
        uint32_t g = mesh.neighbor[f][c];
        if (g != kNone && !done[g] && face[g] == face[f]) done[g] = 1, stack.push_back(g);
      }
    }
    charts.push_back(std::move(chart));
  }
  return charts;
}

// Projects a chart onto the plane of its cube face, seen from outside (counter-clockwise kept).
ChartCheck box_chart(const AtlasMesh& mesh, Chart& chart, double max_stretch) {
  Vec3 axes[6][2] = {{{0, 1, 0}, {0, 0, 1}}, {{0, 0, 1}, {0, 1, 0}}, {{0, 0, 1}, {1, 0, 0}},
                     {{1, 0, 0}, {0, 0, 1}}, {{1, 0, 0}, {0, 1, 0}}, {{0, 1, 0}, {1, 0, 0}}};
  int k = cube_face(mesh.normal[chart.faces[0]]);
  Vec3 origin = mesh.positions[chart.vertex[0]];
  chart.uv.resize(chart.vertex.size());
  for (size_t v = 0; v < chart.vertex.size(); ++v) {
    Vec3 d = mesh.positions[chart.vertex[v]] - origin;
    chart.uv[v] = {dot(d, axes[k][0]), dot(d, axes[k][1])};
  }
  return check_chart(mesh, chart, max_stretch);
}

// Normalized L2 stretch of one chart (metrics.h) and its parts S = sum A3 L2^2, a = sum A2.
struct ChartStretch {
  double s = 0, a2 = 0, a3 = 0, sigma = 0;
  double l2() const { return a3 > 0 ? std::sqrt(s * a2) / a3 : 1.0; }
  // Its worst triangle's L-inf stretch in the atlas: the density rule scales the chart by
  // k = (S / a)^(1/4), dividing sigma by k (the global normalization is about 1).
  double linf() const { return s > 0 && a2 > 0 ? sigma * std::sqrt(std::sqrt(a2 / s)) : 1.0; }
};
ChartStretch chart_stretch(const AtlasMesh& mesh, const Chart& c) {
  ChartStretch r;
  for (size_t i = 0; i < c.faces.size(); ++i) {
    Vec3 q[3];
    Vec2 p[3];
    for (int k = 0; k < 3; ++k) q[k] = mesh.positions[c.vertex[c.tris[i][k]]], p[k] = c.uv[c.tris[i][k]];
    TriangleStretch st = triangle_stretch(q, p);
    r.s += st.area3d * st.l2_squared;
    r.a2 += st.area2d;
    r.a3 += st.area3d;
    r.sigma = std::max(r.sigma, st.sigma_max);
  }
  return r;
}

// Charts above this many faces are split before their first solve, and merged unions above it
// are solved from their parts by conjugate gradients: a direct solve's time per triangle grows
// with the chart (about 2 us at 10k faces, 20 us at 190k on the bench machine), CG's does not.
constexpr size_t kDirectSolveFaces = 20000;
constexpr int kMergeIterations = 100;  // 30 gave more charts and angle distortion, 300 took 1.5x longer for little

// Merging by flattened distortion: neighbouring charts, most shared boundary first, are joined
// when the union is a disk that flattens validly with L2 stretch within tolerance and L-inf
// stretch within linf_limit (or its parts' own). With the
// density rule above, the atlas's L2 stretch is the area-weighted mean of its charts' L2, so a
// per-chart bound is a bound for the atlas. Rounds of disjoint pairs, each round in parallel.
size_t merge_charts(const AtlasMesh& mesh, std::vector<Chart>& charts, std::vector<uint32_t>& owner,
                    SolverMethod solver, double max_stretch, double tolerance) {
  // Merges may not push a chart's L-inf stretch above this (or above its parts' own).
  const double linf_limit = 2.0;
  std::vector<double> linf(charts.size());
  for (size_t i = 0; i < charts.size(); ++i) linf[i] = chart_stretch(mesh, charts[i]).linf();
  size_t merges = 0;
  std::vector<uint8_t> alive(charts.size(), 1);
  for (uint32_t i = 0; i < charts.size(); ++i)
    for (uint32_t f : charts[i].faces) owner[f] = i;
  std::vector<std::pair<uint32_t, uint32_t>> rejected;
  // Four rounds: later ones solve nearly the whole mesh again to accept a few merges (measured
  // on the reference meshes: they cost up to half the flattening time and raised L-inf).
  for (int round = 0; round < 4; ++round) {
    // Degenerate faces add no perimeter of their own (they still bound their neighbours).
    std::vector<ChartPair> pairs;
    for (const ChartPair& p : neighbouring_chart_pairs(
             mesh, charts.size(), [&](uint32_t f) { return owner[f]; },
             [&](uint32_t f) { return !mesh.degenerate[f]; }))
      if (p.score >= 0.05 && !std::binary_search(rejected.begin(), rejected.end(), std::make_pair(p.a, p.b)))
        pairs.push_back(p);
    std::vector<uint8_t> busy(charts.size(), 0);
    std::vector<ChartPair> chosen;
    for (const ChartPair& p : pairs)
      if (!busy[p.a] && !busy[p.b]) busy[p.a] = busy[p.b] = 1, chosen.push_back(p);
    if (chosen.empty()) break;
    for (const ChartPair& p : chosen)
      for (uint32_t f : charts[p.b].faces) owner[f] = p.a;
    std::vector<Chart> merged(chosen.size());
    std::vector<uint8_t> ok(chosen.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, chosen.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        std::vector<uint32_t> faces = charts[chosen[i].a].faces;
        faces.insert(faces.end(), charts[chosen[i].b].faces.begin(), charts[chosen[i].b].faces.end());
        Chart c = make_chart(mesh, std::move(faces), owner, chosen[i].a);
        if (!c.is_disk()) continue;
        // Large unions start from their flattened parts (linear time); small ones solve exactly.
        std::vector<Vec2> guess;
        bool from_parts = solver == SolverMethod::LSCM && c.faces.size() > kDirectSolveFaces &&
                          union_guess(charts[chosen[i].a], charts[chosen[i].b], c, guess);
        ChartCheck check = from_parts ? parametrize_chart_from(mesh, c, guess, kMergeIterations, max_stretch)
                                      : parametrize_chart(mesh, c, solver, max_stretch);
        if (!check.ok) continue;
        ChartStretch u = chart_stretch(mesh, c);
        if (u.l2() > 1 + tolerance) continue;
        // The worst triangle must not get much worse than either part's (L-inf of the atlas).
        double linf_bound = std::max({linf_limit, linf[chosen[i].a], linf[chosen[i].b]});
        if (u.linf() > linf_bound) continue;
        ok[i] = 1;
        merged[i] = std::move(c);
      }
    });
    size_t accepted = 0;
    for (size_t i = 0; i < chosen.size(); ++i) {
      const ChartPair& p = chosen[i];
      if (ok[i]) {
        charts[p.a] = std::move(merged[i]);
        linf[p.a] = chart_stretch(mesh, charts[p.a]).linf();
        charts[p.b] = Chart{};
        alive[p.b] = 0;
        ++accepted;
      } else {
        for (uint32_t f : charts[p.b].faces) owner[f] = p.b;
        rejected.push_back({p.a, p.b});
      }
    }
    // A merged chart is new: its old rejections no longer hold.
    std::vector<std::pair<uint32_t, uint32_t>> keep;
    for (const auto& r : rejected) {
      bool stale = false;
      for (size_t i = 0; i < chosen.size(); ++i)
        if (ok[i] && (r.first == chosen[i].a || r.second == chosen[i].a)) stale = true;
      if (!stale) keep.push_back(r);
    }
    rejected = std::move(keep);
    std::sort(rejected.begin(), rejected.end());
    merges += accepted;
    if (!accepted) break;
  }
  std::vector<Chart> out;
  for (size_t i = 0; i < charts.size(); ++i)
    if (alive[i]) out.push_back(std::move(charts[i]));
  charts = std::move(out);
  for (uint32_t i = 0; i < charts.size(); ++i)
    for (uint32_t f : charts[i].faces) owner[f] = i;
  return merges;
}

// Splits a flattened chart in two keeping its UVs (a part of an injective map is injective):
// used when one big chart leaves the square half empty.
std::vector<Chart> split_flattened(const AtlasMesh& mesh, const Chart& chart, std::vector<uint32_t>& owner,
                                   uint32_t id, uint32_t spare_id) {
  std::vector<std::vector<uint32_t>> parts = split_faces(mesh, chart.faces, owner, id);
  std::vector<Chart> out;
  if (parts.size() < 2) return out;
  for (size_t k = 0; k < parts.size(); ++k)
    for (uint32_t f : parts[k]) owner[f] = spare_id + uint32_t(k);
  for (size_t k = 0; k < parts.size(); ++k) {
    Chart c = make_chart(mesh, parts[k], owner, spare_id + uint32_t(k));
    c.uv.assign(c.vertex.size(), {});
    for (size_t i = 0; i < c.faces.size(); ++i) {
      size_t j = size_t(std::lower_bound(chart.faces.begin(), chart.faces.end(), c.faces[i]) - chart.faces.begin());
      for (int v = 0; v < 3; ++v) c.uv[c.tris[i][v]] = chart.uv[chart.tris[j][v]];
    }
    out.push_back(std::move(c));
  }
  return out;
}

// The summed 3D length of every chart's boundary.
double total_perimeter(const AtlasMesh& mesh, const std::vector<Chart>& charts) {
  double sum = 0;
  for (const Chart& c : charts)
    for (size_t i = 0; i < c.faces.size(); ++i)
      for (int e = 0; e < 3; ++e)
        if (!c.linked[i][e]) sum += mesh.edge_length(c.faces[i], e);
  return sum;
}

double packed_utilization(const std::vector<Chart>& charts, const PackResult& packed) {
  double area = 0;
  for (const Chart& c : charts)
    for (const auto& t : c.tris) area += 0.5 * cross(c.uv[t[1]] - c.uv[t[0]], c.uv[t[2]] - c.uv[t[0]]);
  return area * packed.scale * packed.scale / (double(packed.width) * packed.height);
}

// The charts' UVs handed to the packer (pointers into `charts`).
PackResult pack(const std::vector<Chart>& charts, const PackOptions& options) {
  std::vector<PackChart> in(charts.size());
  for (size_t i = 0; i < charts.size(); ++i) {
    const Chart& c = charts[i];
    in[i].uv = &c.uv, in[i].tris = &c.tris;
    for (size_t f = 0; f < c.tris.size(); ++f)
      for (int e = 0; e < 3; ++e)
        if (!c.linked[f][e]) in[i].boundary.push_back({c.tris[f][e], c.tris[f][(e + 1) % 3]});
  }
  return pack_charts(in, options);
}

void validate(const AtlasOptions& options) {
  if (options.uv_set < 0 || options.uv_set > 7) throw Error("atlas: UV set must be in 0..7");
  if (options.texels_per_unit <= 0 &&
      (options.width < 1 || options.height < 1 || options.width > 16384 || options.height > 16384))
    throw Error("atlas: size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
                " outside 1..16384");
  if (!(options.texels_per_unit >= 0) || !std::isfinite(options.texels_per_unit))
    throw Error("atlas: texels per unit must be a positive number");
  if (options.padding < 0 || options.padding > 256) throw Error("atlas: padding must be in 0..256");
  if (!(options.max_stretch >= 1)) throw Error("atlas: max stretch must be at least 1");
  if (options.pack_effort < 1 || options.pack_effort > 64) throw Error("atlas: pack effort must be in 1..64");
}

// Segmentation: the faces of each chart to be.
std::vector<std::vector<uint32_t>> segment_charts(const AtlasMesh& mesh, const AtlasOptions& options) {
  if (options.method == AtlasMethod::Box) return box_segments(mesh);
  SegmentOptions seg;
  seg.cone_degrees = options.cone_degrees;
  seg.merge_cone_degrees = options.cone_degrees * 1.25;
  return segment(mesh, seg);
}

// Charts above kDirectSolveFaces halved (geodesically) until none is: the merge rounds join
// what flattens well together again, from the halves' solutions. Level by level, the charts
// of a level split on every core: each carries a temporary label of its own, set before and
// cleared after, so a split only reads `owner` and walks its own faces, as one at a time did.
std::vector<std::vector<uint32_t>> halve_large(const AtlasMesh& mesh, std::vector<std::vector<uint32_t>> pending,
                                               std::vector<uint32_t>& owner) {
  std::vector<std::vector<uint32_t>> out;
  while (!pending.empty()) {
    std::vector<std::vector<uint32_t>> level;
    for (auto& faces : pending) (faces.size() <= kDirectSolveFaces ? out : level).push_back(std::move(faces));
    pending.clear();
    auto label = [](size_t k) { return kNone - 1 - uint32_t(k); };
    for (size_t k = 0; k < level.size(); ++k)
      for (uint32_t f : level[k]) owner[f] = label(k);
    std::vector<std::vector<std::vector<uint32_t>>> parts(level.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, level.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t k = r.begin(); k != r.end(); ++k) parts[k] = split_faces(mesh, level[k], owner, label(k));
    });
    for (size_t k = 0; k < level.size(); ++k) {
      for (uint32_t f : level[k]) owner[f] = kNone;
      if (parts[k].size() < 2) {
        out.push_back(std::move(level[k]));
        continue;
      }
      for (auto& p : parts[k]) pending.push_back(std::move(p));
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return out;
}

// Flattening: rounds of parallel solves; charts that fail are split and go to the next round.
// Sets owner[f] to the chart each face ended in (ids of this stage, not the returned order).
std::vector<Chart> flatten_charts(const AtlasMesh& mesh, std::vector<std::vector<uint32_t>> pending,
                                  std::vector<uint32_t>& owner, const AtlasOptions& options, AtlasReport& report) {
  std::vector<Chart> charts;
  const SolverMethod solver = solver_of(options.method);
  if (solver == SolverMethod::LSCM && options.method != AtlasMethod::Box) pending = halve_large(mesh, std::move(pending), owner);
  uint32_t next_id = 0;
  while (!pending.empty()) {
    for (size_t i = 0; i < pending.size(); ++i)
      for (uint32_t f : pending[i]) owner[f] = next_id + uint32_t(i);
    std::vector<Chart> solved(pending.size());
    std::vector<uint8_t> ok(pending.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, pending.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i) {
        Chart c = make_chart(mesh, pending[i], owner, next_id + uint32_t(i));
        if (!c.is_disk()) continue;
        ChartCheck check = options.method == AtlasMethod::Box ? box_chart(mesh, c, options.max_stretch)
                                                              : parametrize_chart(mesh, c, solver, options.max_stretch);
        if (check.ok) ok[i] = 1, solved[i] = std::move(c);
      }
    });
    std::vector<std::vector<uint32_t>> next;
    for (size_t i = 0; i < pending.size(); ++i) {
      if (ok[i]) {
        charts.push_back(std::move(solved[i]));
        continue;
      }
      ++report.split_charts;
      auto parts = split_faces(mesh, pending[i], owner, next_id + uint32_t(i));
      if (parts.size() < 2) {
        // A single face that cannot be checked (should not happen): lay it out alone anyway.
        Chart c = make_chart(mesh, pending[i], owner, next_id + uint32_t(i));
        parametrize_chart(mesh, c, solver, INFINITY);
        charts.push_back(std::move(c));
        continue;
      }
      for (auto& p : parts) next.push_back(std::move(p));
    }
    next_id += uint32_t(pending.size());
    pending = std::move(next);
  }
  return charts;
}

// One density for all charts (the rule at the top of this file), each centered on its mean UV.
void scale_to_one_density(const AtlasMesh& mesh, std::vector<Chart>& charts) {
  for (Chart& c : charts) {
    const ChartStretch st = chart_stretch(mesh, c);
    double k = (st.s > 0 && st.a2 > 0) ? std::sqrt(std::sqrt(st.s / st.a2)) : 1.0;
    Vec2 center{};
    for (Vec2 p : c.uv) center = center + p;
    center = center * (1.0 / double(c.uv.size()));
    for (Vec2& p : c.uv) p = (p - center) * k;
  }
}

// Efforts above 8 buy the look-ahead placement rules and ruin-and-recreate steps (pack.cpp)
// instead of orders, which stop paying there (mean utilization 0.731 / 0.730 / 0.732 at 8 / 16 /
// 32 orders, lab note 2026-12-25-atlas-session13.md). The rules won on meshes with many charts,
// the steps on meshes with few (lab note 2026-12-25-atlas-session14.md).
constexpr int kMostOrders = 8;
int refine_steps(int effort) { return effort > kMostOrders ? 100 * (effort - kMostOrders) : 0; }
// With 1 or 4 turns (pack_rotate none, 90) a packing costs a fraction of a free-rotation one,
// so effort 8 already tries the rules there: on the reference meshes mean utilization 0.646 ->
// 0.656 (none) and 0.695 -> 0.704 (90), packing 0.7 -> 2.5 s and 1.8 -> 6.7 s for all eight,
// still less than free rotation's 7.9 s; held-out meshes +0.004 and +0.006 (lab note
// 2026-12-25-atlas-session14.md).
int lookahead_runs(int effort, PackRotate rotate) {
  const int from = rotate == PackRotate::Free ? kMostOrders + 1 : kMostOrders;
  return effort >= from ? 3 : 1;
}

// Packing. A few large charts can leave much of a fixed square empty (a long or star-shaped
// chart): splitting the largest one lets the pieces nest. Kept only when the packing improves.
// The trials are compared on packings at half resolution (a quarter of the work each); only the
// chosen layout is packed again at full resolution. Leaves owner[f] = the chart index of face f.
constexpr size_t kSplitMaxCharts = 12;
constexpr double kSplitBelow = 0.78;  // the utilization issue 19 aims at
constexpr int kSplitAttempts = 6;

PackResult pack_atlas(const AtlasMesh& mesh, std::vector<Chart>& charts, std::vector<uint32_t>& owner,
                      const AtlasOptions& options) {
  PackOptions pack_options;
  pack_options.width = options.width;
  pack_options.height = options.height;
  pack_options.texels_per_unit = options.texels_per_unit;
  pack_options.padding = options.padding;
  pack_options.effort = std::min(options.pack_effort, kMostOrders);
  pack_options.refine_steps = refine_steps(options.pack_effort);
  pack_options.lookahead_runs = lookahead_runs(options.pack_effort, options.pack_rotate);
  pack_options.rotation = options.pack_rotate == PackRotate::None      ? PackRotation::None
                          : options.pack_rotate == PackRotate::Quarter ? PackRotation::Quarter
                                                                       : PackRotation::Free;
  PackResult packed = pack(charts, pack_options);
  if (options.texels_per_unit <= 0 && !charts.empty() &&
      charts.size() <= kSplitMaxCharts && packed_utilization(charts, packed) < kSplitBelow) {
    bool coarse = options.width >= 256 && options.height >= 256;
    PackOptions trial_options = pack_options;
    // The trials compare plain greedy packings; a kept split is packed again at full resolution
    // with the rules and refinement (below 256 texels its trial packing is kept as it is).
    trial_options.refine_steps = 0;
    trial_options.lookahead_runs = 1;
    if (coarse) {
      trial_options.width = options.width / 2, trial_options.height = options.height / 2;
      trial_options.padding = (options.padding + 1) / 2;
    }
    auto pack_trial = [&](const std::vector<Chart>& cs, double initial_scale) {
      PackOptions o = trial_options;
      o.initial_scale = initial_scale;  // splitting changes the best scale little
      return pack(cs, o);
    };
    PackResult base = coarse ? pack_trial(charts, packed.greedy_scale / 2) : packed;
    double best = packed_utilization(charts, base);
    const double unsplit = packed_utilization(charts, packed);
    std::vector<Chart> trial = charts, kept = charts;
    bool changed = false;
    for (int attempt = 0; attempt < kSplitAttempts && best < kSplitBelow; ++attempt) {
      size_t largest = 0;
      for (size_t i = 1; i < trial.size(); ++i)
        if (trial[i].faces.size() > trial[largest].faces.size()) largest = i;
      for (uint32_t i = 0; i < trial.size(); ++i)
        for (uint32_t f : trial[i].faces) owner[f] = i;
      std::vector<Chart> parts = split_flattened(mesh, trial[largest], owner, uint32_t(largest), uint32_t(trial.size()));
      if (parts.size() < 2) break;
      trial.erase(trial.begin() + long(largest));
      for (Chart& p : parts) trial.push_back(std::move(p));
      PackResult trial_packed = pack_trial(trial, base.scale);
      double u = packed_utilization(trial, trial_packed);
      // A box atlas's charts are the cube's faces: split one only when density gains more,
      // relatively, than the charts' outline grows (a cube keeps its six).
      bool worth = options.method == AtlasMethod::Box ? u / best > total_perimeter(mesh, trial) / total_perimeter(mesh, charts)
                                                      : u > best * 1.01;
      if (worth) {
        best = u;
        charts = trial;
        base = std::move(trial_packed);
        changed = true;
      }
    }
    if (changed && coarse) {
      PackOptions o = pack_options;
      o.initial_scale = 2 * base.scale;
      PackResult full = pack(charts, o);
      // The half-resolution trials only estimate: the split charts stay only if they also
      // pack denser at full resolution.
      if (packed_utilization(charts, full) > unsplit)
        packed = std::move(full);
      else
        charts = std::move(kept);
    } else if (changed) {
      packed = std::move(base);
    }
  }
  for (uint32_t i = 0; i < charts.size(); ++i)
    for (uint32_t f : charts[i].faces) owner[f] = i;
  return packed;
}

// UVs out: one value per chart vertex; degenerate triangles collapse onto one point.
void write_uvs(Model& model, const std::vector<uint32_t>& objects, const AtlasMesh& mesh,
               const std::vector<Chart>& charts, const std::vector<uint32_t>& owner, const PackResult& packed,
               int uv_set, AtlasReport& report) {
  std::vector<CornerAttribute<Vec2>> out(model.objects.size());
  for (uint32_t o : objects) {
    out[o].index.assign(3 * model.objects[o].triangles.size(), 0);
    report.chart_of_triangle[o].assign(model.objects[o].triangles.size(), -1);
  }
  // Per welded vertex, the first UV value written for it: degenerate triangles collapse onto it.
  std::vector<std::pair<uint32_t, uint32_t>> value_of_position(mesh.welded_count, {kNone, kNone});
  for (size_t ci = 0; ci < charts.size(); ++ci) {
    const Chart& c = charts[ci];
    double cs = std::cos(packed.angle[ci]), sn = std::sin(packed.angle[ci]);
    uint32_t o = mesh.object[c.faces[0]];
    uint32_t base = uint32_t(out[o].values.size());
    for (size_t v = 0; v < c.vertex.size(); ++v) {
      Vec2 p = c.uv[v];
      Vec2 t = Vec2{cs * p.x - sn * p.y, sn * p.x + cs * p.y} * packed.scale + packed.offset[ci];
      out[o].values.push_back({t.x / packed.width, t.y / packed.height});
      auto& first = value_of_position[mesh.welded[c.vertex[v]]];
      if (first.first == kNone) first = {o, base + uint32_t(v)};
    }
    for (size_t i = 0; i < c.faces.size(); ++i) {
      uint32_t f = c.faces[i];
      for (int k = 0; k < 3; ++k) out[o].index[3 * mesh.source_triangle[f] + k] = base + c.tris[i][k];
      report.chart_of_triangle[o][mesh.source_triangle[f]] = int(ci);
    }
  }
  for (uint32_t f = 0; f < mesh.face_count(); ++f) {
    if (owner[f] != kNone && !mesh.degenerate[f]) continue;
    uint32_t o = mesh.object[f];
    auto [vo, value] = value_of_position[mesh.welded[mesh.triangles[f][0]]];
    if (vo != o) {
      value = uint32_t(out[o].values.size());
      out[o].values.push_back({0, 0});
    }
    for (int k = 0; k < 3; ++k) out[o].index[3 * mesh.source_triangle[f] + k] = value;
  }
  for (uint32_t o : objects) {
    Object& obj = model.objects[o];
    if (int(obj.uvs.size()) <= uv_set) obj.uvs.resize(uv_set + 1);
    obj.uvs[uv_set] = std::move(out[o]);
  }
}

// The atlas's metrics, measured on the parametrized objects only.
UvMetrics measure_parametrized(const Model& model, const std::vector<uint32_t>& objects, int uv_set, int width,
                               int height) {
  Model measured;
  for (uint32_t o : objects) {
    Object copy;
    copy.positions = model.objects[o].positions;
    copy.triangles = model.objects[o].triangles;
    copy.transform = model.objects[o].transform;
    copy.uvs.resize(uv_set + 1);
    copy.uvs[uv_set] = model.objects[o].uvs[uv_set];
    measured.objects.push_back(std::move(copy));
  }
  return measure_uvs(measured, uv_set, width, height);
}

}  // namespace

AtlasReport build_atlas(Model& model, const AtlasOptions& options, const ProgressFn& progress) {
  Stopwatch total;
  validate(options);
  auto report_progress = [&](const char* stage, double f) {
    if (progress) progress(stage, f);
  };

  AtlasReport report;
  std::vector<uint32_t> objects;
  for (uint32_t i = 0; i < model.objects.size(); ++i) {
    if (model.objects[i].triangles.empty()) continue;
    if (model.objects[i].has_uvs(options.uv_set) && !options.reparam)
      ++report.objects_kept;
    else
      objects.push_back(i);
  }
  report.objects_parametrized = objects.size();
  report.width = options.width, report.height = options.height;
  report.chart_of_triangle.resize(model.objects.size());
  if (objects.empty()) {
    report.seconds_total = total.seconds();
    return report;
  }

  Stopwatch stage;
  report_progress("segment", 0);
  AtlasMesh mesh = build_atlas_mesh(model, objects);
  report.degenerate_triangles = mesh.degenerate_faces;
  report.nonmanifold_edges = mesh.nonmanifold_edges;
  std::vector<std::vector<uint32_t>> pending = segment_charts(mesh, options);
  report.seconds_segment = stage.seconds();

  stage.restart();
  report_progress("parametrize", 0);
  std::vector<uint32_t> owner(mesh.face_count(), kNone);
  std::vector<Chart> charts = flatten_charts(mesh, std::move(pending), owner, options, report);
  if (options.method != AtlasMethod::Box)
    report.merged_charts = merge_charts(mesh, charts, owner, solver_of(options.method), options.max_stretch,
                                        options.merge_tolerance);
  report.charts = charts.size();
  scale_to_one_density(mesh, charts);
  report.seconds_parametrize = stage.seconds();

  stage.restart();
  report_progress("pack", 0);
  PackResult packed = pack_atlas(mesh, charts, owner, options);
  report.charts = charts.size();
  report.utilization_by_effort = packed.fill_by_effort;
  report.width = packed.width;
  report.height = packed.height;
  report.seconds_pack = stage.seconds();

  write_uvs(model, objects, mesh, charts, owner, packed, options.uv_set, report);
  report.metrics = measure_parametrized(model, objects, options.uv_set, report.width, report.height);
  report_progress("pack", 1);
  report.seconds_total = total.seconds();
  return report;
}

}  // namespace kiln
