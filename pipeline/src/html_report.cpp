// The HTML report (html_report.h). One section per function: maps with their overlays, the
// figures table, the convergence plot, the plan, the 3D view. The figures come from the JSON
// report functions, parsed back.
#include "kiln/pipeline/html_report.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include <unistd.h>

#include "html_text.h"
#include "kiln/bake/plan.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/pipeline/viewer.h"
#include "kiln/raster/image.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using detail::base64;
using detail::html_escape;

// ---- text ---------------------------------------------------------------------------------

std::string num(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

// A JSON value as text: numbers exactly as the JSON report holds them.
std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

// ---- files --------------------------------------------------------------------------------

// A fresh directory under the system's temporary directory, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    static std::atomic<unsigned> counter{0};
    const auto t = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ = fs::temp_directory_path() /
            ("kiln-html-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + std::to_string(t));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::vector<uint8_t> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot read it for the HTML report");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// An 8-bit PNG of `image` (sRGB-encoded when its colour space is sRGB), through kiln's writer.
std::vector<uint8_t> png_bytes(const Image& image) {
  TempDir dir;
  const fs::path p = dir.path() / "image.png";
  write_image(image, p, ImageWriteOptions{PixelType::UInt8});
  return read_bytes(p);
}

std::string png_uri(const Image& image) { return "data:image/png;base64," + base64(png_bytes(image)); }

std::string relative_link(const fs::path& file, const fs::path& html) {
  const fs::path base = fs::absolute(html).lexically_normal().parent_path();
  fs::path rel = fs::absolute(file).lexically_normal().lexically_relative(base);
  return (rel.empty() ? file : rel).generic_string();
}

// ---- images -------------------------------------------------------------------------------

// Box filter by a whole factor (the last row and column average what is left).
Image downscale(const Image& in, int f) {
  if (f <= 1) return in;
  Image out((in.width + f - 1) / f, (in.height + f - 1) / f, in.channels);
  out.color_space = in.color_space;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      float* o = out.at(x, y);
      int n = 0;
      for (int yy = y * f; yy < std::min(in.height, (y + 1) * f); ++yy)
        for (int xx = x * f; xx < std::min(in.width, (x + 1) * f); ++xx, ++n)
          for (int c = 0; c < in.channels; ++c) o[c] += in.at(xx, yy)[c];
      for (int c = 0; c < in.channels; ++c) o[c] /= float(std::max(n, 1));
    }
  return out;
}

int scale_factor(int w, int h, int max_size) {
  const int m = std::max(w, h), lim = std::max(1, max_size);
  return std::max(1, (m + lim - 1) / lim);
}

struct Range {
  double lo = 0, hi = 0;
};

// The smallest and largest finite value over the colour channels (alpha left out).
Range value_range(const Image& img) {
  const int colour = img.channels == 4 ? 3 : img.channels;
  Range r{INFINITY, -INFINITY};
  for (size_t i = 0; i < img.pixels.size(); ++i) {
    if (int(i % size_t(img.channels)) >= colour || !std::isfinite(img.pixels[i])) continue;
    r.lo = std::min(r.lo, double(img.pixels[i])), r.hi = std::max(r.hi, double(img.pixels[i]));
  }
  return r.lo <= r.hi ? r : Range{};
}

// What the page shows of a map: 8-bit-ready values (float maps mapped from their range to
// [0, 1]), one, three or four channels, downscaled to fit.
struct ShownMap {
  Image image;
  Range range;
  bool normalized = false;
  int factor = 1;
};

ShownMap shown_map(const BakedMap& m, int max_size) {
  ShownMap s;
  s.range = value_range(m.image);
  const int ch = m.image.channels == 2 ? 1 : m.image.channels > 4 ? 3 : m.image.channels;  // _sh: its first three
  Image img(m.image.width, m.image.height, ch);
  img.color_space = m.image.color_space;
  s.normalized = (m.type == PixelType::Half || m.type == PixelType::Float) && (s.range.lo < 0 || s.range.hi > 1);
  const double scale = s.range.hi > s.range.lo ? 1.0 / (s.range.hi - s.range.lo) : 1.0;
  for (size_t p = 0; p < size_t(img.width) * img.height; ++p)
    for (int c = 0; c < ch; ++c) {
      float v = m.image.pixels[p * m.image.channels + c];
      if (!std::isfinite(v)) v = 0;
      if (s.normalized && !(ch == 4 && c == 3)) v = float((v - s.range.lo) * scale);
      img.pixels[p * ch + c] = std::clamp(v, 0.0f, 1.0f);
    }
  s.factor = scale_factor(img.width, img.height, max_size);
  s.image = downscale(img, s.factor);
  return s;
}

// An RGBA overlay of `mask` (one value per full-size texel, > 0 marked) in `colour`, downscaled
// like the maps; `heat` colours by value (0 .. max) instead.
Image mask_overlay(const Image& mask, const float colour[4], int factor, bool heat) {
  double hi = heat ? value_range(mask).hi : 1;
  Image o(mask.width, mask.height, 4);
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x) {
      const float v = mask.at(x, y)[0];
      if (!(v > 0) || !std::isfinite(v)) continue;
      float* p = o.at(x, y);
      if (heat) {
        const float t = hi > 0 ? std::clamp(float(v / hi), 0.0f, 1.0f) : 1.0f;  // blue -> yellow -> red
        p[0] = std::min(1.0f, 2 * t), p[1] = 1 - std::abs(2 * t - 1), p[2] = std::max(0.0f, 1 - 2 * t), p[3] = 0.8f;
      } else {
        for (int c = 0; c < 4; ++c) p[c] = colour[c];
      }
    }
  return downscale(o, factor);
}

// The UV triangles of some objects (of a part: one material, one UDIM tile) drawn at w x h:
// filled (coverage, where no coverage map was baked) and as outlines.
struct UvSelection {
  const Model* model = nullptr;
  int uv_set = 0;
  std::vector<uint32_t> objects;  // empty: all
  std::optional<int> material;    // only triangles of this material (kNoMaterial: without one)
  int tile = 0;                   // UDIM tile (0: any; triangles are moved into [0,1]^2 by whole periods)
};

struct UvOverlays {
  Image filled, outlines;  // RGBA at the shown size
};

void draw_line(Image& img, double x0, double y0, double x1, double y1) {
  const int n = int(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0)))) + 1;
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    const int x = int(std::floor(x0 + (x1 - x0) * t)), y = int(std::floor(y0 + (y1 - y0) * t));
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
    float* p = img.at(x, y);
    p[0] = 1, p[1] = 0.85f, p[2] = 0.1f, p[3] = 1;
  }
}

void fill_triangle(Image& img, const double (&px)[3], const double (&py)[3]) {
  const double area = (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
  if (area == 0) return;
  const int x0 = std::max(0, int(std::floor(std::min({px[0], px[1], px[2]})))),
            x1 = std::min(img.width - 1, int(std::ceil(std::max({px[0], px[1], px[2]})))),
            y0 = std::max(0, int(std::floor(std::min({py[0], py[1], py[2]})))),
            y1 = std::min(img.height - 1, int(std::ceil(std::max({py[0], py[1], py[2]}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double cx = x + 0.5, cy = y + 0.5;
      bool inside = true;
      for (int e = 0; e < 3 && inside; ++e) {
        const int a = e, b = (e + 1) % 3;
        const double edge = (px[b] - px[a]) * (cy - py[a]) - (cx - px[a]) * (py[b] - py[a]);
        inside = area > 0 ? edge >= 0 : edge <= 0;
      }
      if (inside) {
        float* p = img.at(x, y);
        p[0] = 0.1f, p[1] = 0.9f, p[2] = 0.2f, p[3] = 0.4f;
      }
    }
}

UvOverlays uv_overlays(const UvSelection& sel, int w, int h) {
  UvOverlays o{Image(w, h, 4), Image(w, h, 4)};
  for (uint32_t oi = 0; oi < sel.model->objects.size(); ++oi) {
    if (!sel.objects.empty() && std::find(sel.objects.begin(), sel.objects.end(), oi) == sel.objects.end()) continue;
    const Object& ob = sel.model->objects[oi];
    if (!ob.has_uvs(sel.uv_set)) continue;
    for (size_t t = 0; t < ob.triangle_count(); ++t) {
      const int mat = ob.materials.empty() ? kNoMaterial : ob.materials[t];
      if (sel.material && mat != *sel.material) continue;
      Vec2 uv[3];
      for (int c = 0; c < 3; ++c) uv[c] = ob.uvs[sel.uv_set].at(t, c);
      const double bu = std::floor((uv[0].x + uv[1].x + uv[2].x) / 3), bv = std::floor((uv[0].y + uv[1].y + uv[2].y) / 3);
      if (sel.tile && 1001 + int(bu) + 10 * int(bv) != sel.tile) continue;
      double px[3], py[3];
      for (int c = 0; c < 3; ++c) px[c] = (uv[c].x - bu) * w, py[c] = (1 - (uv[c].y - bv)) * h;
      fill_triangle(o.filled, px, py);
      for (int c = 0; c < 3; ++c) draw_line(o.outlines, px[c], py[c], px[(c + 1) % 3], py[(c + 1) % 3]);
    }
  }
  return o;
}

// ---- sections -----------------------------------------------------------------------------

const char* kStyle = R"(<style>
body{font-family:system-ui,sans-serif;margin:1.5em;background:#fafafa;color:#222}
h1{font-size:1.4em}h2{font-size:1.15em;margin-top:1.6em}
table{border-collapse:collapse;font-size:.9em}td,th{border:1px solid #ccc;padding:.2em .5em;text-align:right}
th{background:#eee}td.name,th.name{text-align:left}
.totals{font-size:.9em}
.maps{display:flex;flex-wrap:wrap;gap:1.2em}
figure.map{margin:0;background:#fff;border:1px solid #ddd;padding:.5em;width:512px;max-width:100%}
.stack{position:relative;display:block;width:100%;max-width:512px;background:#888}
.stack img{display:block;width:100%;height:auto;image-rendering:pixelated}
.stack img.overlay{position:absolute;left:0;top:0;display:none}
figcaption{font-size:.85em;margin-top:.4em}label{margin-right:.8em}pre{background:#fff;border:1px solid #ddd;padding:.6em}
</style>
)";

// Overlays are stored once per page (a map of id -> data URI) and put into their <img> by the
// script, so overlays several maps share are embedded once. Once loaded, the page says on the
// console how many of its images the browser decoded (the Chromium test reads it).
const char* kOverlayScript = R"(<script>
document.querySelectorAll('img.overlay').forEach(function(img){img.setAttribute('src',kilnOverlays[img.dataset.overlay]);});
document.querySelectorAll('input.toggle').forEach(function(box){box.addEventListener('change',function(){
  box.closest('figure').querySelectorAll('img.ov-'+box.dataset.kind).forEach(function(img){img.style.display=box.checked?'block':'none';});});});
window.addEventListener('load',function(){var all=document.querySelectorAll('img'),ok=0;
  all.forEach(function(img){if(img.complete&&img.naturalWidth>0)ok++;});
  console.info('kiln report: '+ok+' of '+all.length+' images decoded');});
</script>
)";

struct Page {
  std::string body;
  std::map<std::string, std::string> overlays;  // id -> data URI
  std::string overlay_id(const std::string& key, const Image& img) {
    const std::string id = "ov" + std::to_string(overlays.size());
    auto it = keys.find(key);
    if (it != keys.end()) return it->second;
    overlays[id] = png_uri(img);
    keys[key] = id;
    return id;
  }
  std::map<std::string, std::string> keys;
};

std::string document(const std::string& title, const Page& page, const std::string& scripts) {
  json ov = json::object();
  for (const auto& [id, uri] : page.overlays) ov[id] = uri;
  std::string out = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + html_escape(title) +
                    "</title>\n" + kStyle + "</head><body>\n";
  // The viewer's scripts (three.js) come before the sections whose inline scripts call them.
  out += scripts;
  out += "<h1>" + html_escape(title) + "</h1>\n" + page.body;
  out += "<script>const kilnOverlays=" + ov.dump() + ";</script>\n";
  out += kOverlayScript;
  out += "</body></html>\n";
  return out;
}

struct OverlayRef {
  std::string kind, label, id;
};

std::string color_space_name(const BakedMap& m) {
  return m.image.color_space == ColorSpace::sRGB ? "sRGB" : "linear";
}

// One map: the image, its overlays and toggles, and its caption.
std::string map_figure(const BakedMap& m, const ShownMap& s, const std::vector<OverlayRef>& overlays,
                       const std::string& file_link, const std::string& stem) {
  std::string f = "<figure class=\"map\" data-map=\"" + html_escape(stem) + "\"><div class=\"stack\"><img class=\"map\" alt=\"" +
                  html_escape(stem) + "\" width=\"" + std::to_string(s.image.width) + "\" height=\"" +
                  std::to_string(s.image.height) + "\" src=\"" + png_uri(s.image) + "\">";
  for (const OverlayRef& o : overlays)
    f += "<img class=\"overlay ov-" + o.kind + "\" alt=\"" + html_escape(o.label) + "\" data-overlay=\"" + o.id + "\">";
  f += "</div><figcaption><b>" + html_escape(stem) + "</b> " + std::to_string(m.image.width) + "&times;" +
       std::to_string(m.image.height) + ", " + std::to_string(m.image.channels) + " channel" +
       (m.image.channels == 1 ? "" : "s") + ", " + color_space_name(m) + "; values " + num(s.range.lo) + " .. " +
       num(s.range.hi);
  if (s.normalized) f += " (shown mapped to black .. white)";
  if (s.factor > 1)
    f += "; shown at " + std::to_string(s.image.width) + "&times;" + std::to_string(s.image.height) + " (1/" +
         std::to_string(s.factor) + ")";
  if (!file_link.empty()) f += "<br>file: <a href=\"" + html_escape(file_link) + "\">" + html_escape(file_link) + "</a>";
  if (!overlays.empty()) {
    f += "<br>";
    for (const OverlayRef& o : overlays)
      f += "<label><input type=\"checkbox\" class=\"toggle\" data-kind=\"" + o.kind + "\"> " + html_escape(o.label) + "</label>";
  }
  return f + "</figcaption></figure>\n";
}

// The file a map went to: the written file whose path without extension ends in /<stem>.
std::optional<fs::path> map_file(const std::vector<WrittenFile>& files, const std::string& stem) {
  for (const WrittenFile& w : files) {
    if (!w.note.empty()) continue;
    const std::string p = (w.path.parent_path() / w.path.stem()).generic_string();
    if (p == stem || (p.size() > stem.size() && p.compare(p.size() - stem.size(), stem.size(), stem) == 0 &&
                      p[p.size() - stem.size() - 1] == '/'))
      return w.path;
  }
  return std::nullopt;
}

// The maps of one image set (a bake, a part, a light atlas) with their overlays.
struct MapSet {
  std::string label;                       // "" or the part's label
  std::vector<std::pair<std::string, const BakedMap*>> maps;  // stem, map
  std::optional<UvSelection> uvs;
  const BakeResult* result = nullptr;  // geometry bakes: the per-texel misses (BakeResult::missed)
};

// The texels whose rays missed the high, as a one-channel mask image (empty when none is known).
Image missed_mask(const MapSet& set) {
  if (!set.result || set.result->missed.empty() || set.result->maps.empty()) return {};
  const Image& any = set.result->maps.front().image;
  if (set.result->missed.size() != size_t(any.width) * any.height) return {};
  Image mask(any.width, any.height, 1);
  for (size_t i = 0; i < set.result->missed.size(); ++i) mask.pixels[i] = set.result->missed[i];
  return mask;
}

const BakedMap* find_map(const MapSet& set, const std::string& name) {
  for (const auto& [stem, m] : set.maps)
    if (m->name == name) return m;
  return nullptr;
}

std::string maps_section(Page& page, const MapSet& set, const std::vector<WrittenFile>& files, const HtmlOptions& o) {
  std::string s = "<h2>Maps" + (set.label.empty() ? std::string() : " of " + html_escape(set.label)) + "</h2>\n<div class=\"maps\">\n";
  const std::string key = set.label + "#";
  const BakedMap* coverage = find_map(set, "coverage");
  const BakedMap* miss = find_map(set, "miss");
  const Image missed = miss ? Image{} : missed_mask(set);  // without the miss map, the bake's own record
  std::optional<UvOverlays> uv;
  for (const auto& [stem, m] : set.maps) {
    const ShownMap shown = shown_map(*m, o.max_image_size);
    const std::string size_key = key + std::to_string(m->image.width) + "x" + std::to_string(m->image.height);
    std::vector<OverlayRef> refs;
    if (set.uvs && !uv) uv = uv_overlays(*set.uvs, shown.image.width, shown.image.height);
    const bool uv_fits = uv && uv->filled.width == shown.image.width && uv->filled.height == shown.image.height;
    static const float green[4] = {0.1f, 0.9f, 0.2f, 0.4f}, magenta[4] = {1, 0, 1, 0.85f};
    if (coverage && coverage->image.width == m->image.width && coverage->image.height == m->image.height)
      refs.push_back({"coverage", "coverage", page.overlay_id(size_key + "coverage", mask_overlay(coverage->image, green, shown.factor, false))});
    else if (uv_fits)
      refs.push_back({"coverage", "coverage (UV triangles)", page.overlay_id(size_key + "uvfill", uv->filled)});
    if (miss && miss->image.width == m->image.width)
      refs.push_back({"misses", "misses", page.overlay_id(size_key + "miss", mask_overlay(miss->image, magenta, shown.factor, false))});
    else if (!missed.empty() && missed.width == m->image.width && missed.height == m->image.height)
      refs.push_back({"misses", "misses", page.overlay_id(size_key + "missed", mask_overlay(missed, magenta, shown.factor, false))});
    if (const BakedMap* err = find_map(set, m->name + "-error"); err && err->image.width == m->image.width)
      refs.push_back({"error", "error map (0 .. " + num(value_range(err->image).hi) + ")",
                      page.overlay_id(size_key + err->name, mask_overlay(err->image, green, shown.factor, true))});
    if (uv_fits) refs.push_back({"outlines", "chart outlines", page.overlay_id(size_key + "outlines", uv->outlines)});
    const std::optional<fs::path> file = map_file(files, stem);
    s += map_figure(*m, shown, refs, file ? relative_link(*file, o.path) : "", stem);
  }
  return s + "</div>\n";
}

// The per-map table of a bake's JSON report (its "maps" array).
std::string stats_table(const json& maps) {
  std::string s =
      "<table class=\"stats\"><tr><th class=\"name\">map</th><th>samples/texel</th><th>max</th><th>rays</th>"
      "<th>seconds</th><th>rays/s</th><th>est. RMS error</th><th>misses</th></tr>\n";
  for (const json& m : maps) {
    s += "<tr data-map=\"" + html_escape(m.value("name", "")) + "\"><td class=\"name\">" + html_escape(m.value("name", "")) +
         (m.contains("shared_with") ? " (shares the primary rays)" : "") + "</td><td>" +
         num(m.value("samples_per_texel_mean", 0.0)) + "</td><td>" + value_text(m.value("samples_per_texel_max", json(0))) +
         "</td><td class=\"rays\">" + value_text(m.value("rays", json(0))) + "</td><td>" + num(m.value("seconds", 0.0)) +
         "</td><td>" + num(m.value("rays_per_second", 0.0)) + "</td><td>" + num(m.value("rms_error_estimate", 0.0)) +
         "</td><td>" + value_text(m.value("misses", json(0))) + "</td></tr>\n";
  }
  return s + "</table>\n";
}

// "key value, key value" of a JSON object (nested objects in parentheses).
std::string flat(const json& j) {
  if (!j.is_object()) return html_escape(j.is_number_float() ? num(j.get<double>()) : value_text(j));
  std::string s;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!s.empty()) s += ", ";
    s += html_escape(it.key()) + " " + (it->is_object() ? "(" + flat(*it) + ")" : flat(*it));
  }
  return s;
}

// Raster and primary-ray totals of one bake's JSON report.
std::string totals_list(const json& r) {
  std::string s = "<ul class=\"totals\">\n";
  if (r.contains("size")) s += "<li>size " + flat(r["size"][0]) + "&times;" + flat(r["size"][1]) + "</li>\n";
  if (r.contains("raster")) s += "<li>raster: " + flat(r["raster"]) + "</li>\n";
  if (r.contains("primary_rays")) s += "<li>primary rays: " + flat(r["primary_rays"]) + "</li>\n";
  return s + "</ul>\n";
}

// Estimated RMS error against mean rays per texel, log-log, for every map with convergence
// points; a dashed 1/sqrt(n) line through each map's first point for reference.
std::string convergence_plot(const std::vector<std::pair<std::string, json>>& series) {
  double nlo = INFINITY, nhi = -INFINITY, elo = INFINITY, ehi = -INFINITY;
  for (const auto& [name, pts] : series)
    for (const json& p : pts) {
      const double n = p[0].get<double>(), e = p[1].get<double>();
      if (!(n > 0) || !(e > 0)) continue;
      nlo = std::min(nlo, n), nhi = std::max(nhi, n), elo = std::min(elo, e), ehi = std::max(ehi, e);
    }
  if (!(nlo <= nhi)) return "";
  nlo /= 2, nhi *= 2, elo /= 2, ehi *= 2;
  const double W = 520, H = 320, L = 60, B = 40;
  auto X = [&](double n) { return L + (std::log(n) - std::log(nlo)) / (std::log(nhi) - std::log(nlo)) * (W - L - 10); };
  auto Y = [&](double e) { return H - B - (std::log(e) - std::log(elo)) / (std::log(ehi) - std::log(elo)) * (H - B - 10); };
  std::string s = "<h2>What accuracy costs</h2>\n<p>Estimated RMS error of each sampled map after each sampling pass "
                  "(AO: the pilot, then the adaptive pass; light maps: every doubling of the samples) against the "
                  "rays (samples) per texel; dashed: 1/&radic;n from the first point.</p>\n<svg class=\"convergence\" width=\"520\" height=\"320\" viewBox=\"0 0 520 320\" "
                  "font-size=\"11\">\n<rect x=\"0\" y=\"0\" width=\"520\" height=\"320\" fill=\"#fff\"/>\n";
  s += "<line x1=\"" + num(L) + "\" y1=\"" + num(H - B) + "\" x2=\"" + num(W - 10) + "\" y2=\"" + num(H - B) +
       "\" stroke=\"#000\"/><line x1=\"" + num(L) + "\" y1=\"10\" x2=\"" + num(L) + "\" y2=\"" + num(H - B) +
       "\" stroke=\"#000\"/>\n";
  s += "<text x=\"" + num(W / 2) + "\" y=\"" + num(H - 8) + "\" text-anchor=\"middle\">rays per texel (" + num(nlo * 2) +
       " .. " + num(nhi / 2) + ", log)</text>\n<text x=\"12\" y=\"" + num(H / 2) + "\" transform=\"rotate(-90 12 " +
       num(H / 2) + ")\" text-anchor=\"middle\">est. RMS error (" + num(elo * 2) + " .. " + num(ehi / 2) + ", log)</text>\n";
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};
  int k = 0;
  for (const auto& [name, pts] : series) {
    const std::string c = colours[k++ % 5];
    std::string poly;
    for (const json& p : pts) {
      const double n = p[0].get<double>(), e = p[1].get<double>();
      if (!(n > 0) || !(e > 0)) continue;
      poly += num(X(n), 6) + "," + num(Y(e), 6) + " ";
      s += "<circle cx=\"" + num(X(n), 6) + "\" cy=\"" + num(Y(e), 6) + "\" r=\"3.5\" fill=\"" + c + "\"><title>" +
           html_escape(name) + ": " + num(n) + " rays, error " + num(e) + "</title></circle>\n";
    }
    s += "<polyline points=\"" + poly + "\" fill=\"none\" stroke=\"" + c + "\"/>\n";
    const double n0 = pts[0][0].get<double>(), e0 = pts[0][1].get<double>();
    if (n0 > 0 && e0 > 0)
      s += "<line x1=\"" + num(X(n0), 6) + "\" y1=\"" + num(Y(e0), 6) + "\" x2=\"" + num(X(nhi), 6) + "\" y2=\"" +
           num(Y(e0 * std::sqrt(n0 / nhi)), 6) + "\" stroke=\"" + c + "\" stroke-dasharray=\"4 3\"/>\n";
    s += "<text x=\"" + num(W - 130) + "\" y=\"" + num(20 + 14 * k) + "\" fill=\"" + c + "\">" + html_escape(name) + "</text>\n";
  }
  return s + "</svg>\n";
}

// Maps sampled together (ao, bent-normal, ao-error share their passes) are one series.
std::vector<std::pair<std::string, json>> convergence_series(const json& maps, const std::string& prefix) {
  std::vector<std::pair<std::string, json>> out;
  for (const json& m : maps) {
    if (!m.contains("convergence") || m["convergence"].empty()) continue;
    auto same = std::find_if(out.begin(), out.end(), [&](const auto& s) { return s.second == m["convergence"]; });
    if (same != out.end())
      same->first += ", " + m.value("name", "");
    else
      out.emplace_back(prefix + m.value("name", ""), m["convergence"]);
  }
  return out;
}

std::string warnings_section(const std::vector<std::string>& warnings) {
  if (warnings.empty()) return "";
  std::string s = "<h2>Warnings</h2>\n<ul>\n";
  for (const std::string& w : warnings) s += "<li>" + html_escape(w) + "</li>\n";
  return s + "</ul>\n";
}

std::string files_section(const std::vector<WrittenFile>& files, const HtmlOptions& o) {
  std::string s = "<h2>Files</h2>\n<ul>\n";
  for (const WrittenFile& f : files) {
    const std::string link = relative_link(f.path, o.path);
    s += "<li><a href=\"" + html_escape(link) + "\">" + html_escape(link) + "</a>" + (f.note.empty() ? "" : " (" + html_escape(f.note) + ")") + "</li>\n";
  }
  return s + "</ul>\n";
}

// The 3D view: the baked asset (and the high when given), each a .glb.
std::string viewer_part(const std::vector<ViewerModel>& models, std::string& scripts) {
  if (models.empty()) return "";
  scripts += viewer_scripts();
  return "<h2>The baked asset</h2>\n" + viewer_section(models);
}

std::vector<uint8_t> glb_of(const Model& model, const TempDir& tmp, const std::string& name) {
  const fs::path p = tmp.path() / (name + ".glb");
  save_mesh(model, p);
  return read_bytes(p);
}

bool is_glb(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e == ".glb";
}

std::vector<ViewerModel> geometry_models(const GeometryBake& bake, const HtmlOptions& o) {
  std::vector<ViewerModel> models;
  if (!o.viewer || bake.layout.udim) return models;  // glTF has no UDIM tiles
  TempDir tmp;
  if (!o.gltf.empty() && is_glb(o.gltf) && fs::exists(o.gltf)) {
    models.push_back({"baked", read_bytes(o.gltf)});
  } else {
    OutputOptions out;
    out.dir = tmp.path() / "maps";
    out.gltf = tmp.path() / "baked.glb";
    write_outputs(bake, out);
    models.push_back({"baked", read_bytes(out.gltf)});
  }
  // The high's .glb holds at least its positions and indices: when those alone pass the
  // viewer's limit it is not written at all.
  size_t high_floor = 0;
  if (bake.high)
    for (const Object& ob : bake.high->objects) high_floor += ob.positions.size() * 12 + ob.triangle_count() * 12;
  if (bake.high && high_floor <= ViewerOptions{}.max_embedded_bytes) {
    std::vector<uint8_t> high = glb_of(*bake.high, tmp, "high");
    if (high.size() <= ViewerOptions{}.max_embedded_bytes) models.push_back({"high", std::move(high)});
  }
  return models;
}

MapSet geometry_set(const GeometryBake& bake, const std::string& label, const BakeResult& result, const BakePart* part) {
  MapSet set;
  set.label = label;
  for (const BakedMap& m : result.maps) set.maps.emplace_back(part ? part->file_stem(m.name) : m.name, &m);
  UvSelection uv;
  uv.model = bake.low.get();
  uv.uv_set = bake.settings.uv_set;
  if (part && bake.layout.split_by != SplitBy::None) uv.material = part->material;
  if (part) uv.tile = part->tile;
  set.uvs = uv;
  set.result = &result;
  return set;
}

}  // namespace

std::string html_report(const GeometryBake& bake, const std::vector<WrittenFile>& files, const HtmlOptions& o) {
  const json report = json::parse(report_json(bake));
  Page page;
  std::string scripts;
  std::vector<std::pair<std::string, json>> series;
  if (bake.parts.empty()) {
    page.body += "<h2>Figures</h2>\n" + totals_list(report) + stats_table(report["maps"]);
    series = convergence_series(report["maps"], "");
    page.body += maps_section(page, geometry_set(bake, "", bake.result, nullptr), files, o);
  } else {
    const json& parts = report["parts"];
    for (size_t i = 0; i < bake.parts.size(); ++i) {
      const BakePart& p = bake.parts[i];
      page.body += "<h2>Figures of " + html_escape(p.label()) + "</h2>\n" + totals_list(parts[i]) + stats_table(parts[i]["maps"]);
      for (auto& s : convergence_series(parts[i]["maps"], p.label() + ": ")) series.push_back(std::move(s));
    }
    for (const BakePart& p : bake.parts) page.body += maps_section(page, geometry_set(bake, p.label(), p.result, &p), files, o);
  }
  page.body += convergence_plot(series);
  page.body += viewer_part(geometry_models(bake, o), scripts);
  page.body += warnings_section(bake.warnings) + files_section(files, o);
  return document(o.title.empty() ? "kiln bake" : o.title, page, scripts);
}

namespace {

std::string light_figures(const json& r) {
  std::string s = "<h2>Figures</h2>\n<table class=\"stats\"><tr><th>rays</th><th>seconds</th><th>rays/s</th>"
                  "<th>samples/texel</th><th>max</th><th>est. RMS relative error</th><th>covered texels</th></tr>\n";
  s += "<tr><td class=\"rays\">" + value_text(r["rays"]) + "</td><td>" + num(r.value("seconds", 0.0)) + "</td><td>" +
       num(r.value("rays_per_second", 0.0)) + "</td><td>" + num(r["samples_per_texel"].value("mean", 0.0)) + "</td><td>" +
       value_text(r["samples_per_texel"]["max"]) + "</td><td>" + num(r.value("rms_relative_error", 0.0)) + "</td><td>" +
       value_text(r["covered_texels"]) + "</td></tr>\n</table>\n";
  s += "<table class=\"passes\"><tr><th class=\"name\">pass</th><th>rays</th></tr>\n";
  for (const json& p : r["passes"])
    s += "<tr><td class=\"name\">" + html_escape(p.value("name", "")) + "</td><td class=\"rays\">" + value_text(p["rays"]) +
         "</td></tr>\n";
  s += "</table>\n<p>leaks: " + flat(r["leaks"]) + "</p>\n";
  return s;
}

std::string plan_section(const LightBake& bake) {
  return "<h2>The plan</h2>\n<p>Which lights, shadow rays, environment sampling and indirect passes ran for which "
         "receiver, and what was culled and why.</p>\n<pre class=\"plan\">" +
         html_escape(plan_text(bake.result.plan, *bake.scene)) + "</pre>\n";
}

std::vector<ViewerModel> light_models(const LightBake& bake, const HtmlOptions& o) {
  std::vector<ViewerModel> models;
  if (!o.viewer) return models;
  if (!o.gltf.empty() && is_glb(o.gltf) && fs::exists(o.gltf)) {
    models.push_back({"baked", read_bytes(o.gltf)});
    return models;
  }
  TempDir tmp;
  OutputOptions out;
  out.dir = tmp.path() / "maps";
  out.gltf = tmp.path() / "baked.glb";
  std::vector<std::string> warnings;
  write_outputs(bake, out, &warnings);
  models.push_back({"baked", read_bytes(out.gltf)});
  return models;
}

// One atlas of all receivers; per object, one set per receiver (maps <prefix>_<map>).
std::vector<MapSet> light_sets(const LightBake& bake) {
  const BakePlan& plan = bake.result.plan;
  UvSelection uv;
  uv.model = &bake.scene->model;
  uv.uv_set = bake.settings.uv_set;
  if (!plan.per_object || plan.images.size() != plan.receivers.size()) {
    MapSet set;
    for (const BakedMap& m : bake.result.maps) set.maps.emplace_back(m.name, &m);
    uv.objects = plan.receivers;
    if (!plan.per_object) set.uvs = uv;
    return {set};
  }
  std::vector<MapSet> sets;
  for (size_t i = 0; i < plan.receivers.size(); ++i) {
    MapSet set;
    set.label = plan.images[i];
    const std::string prefix = plan.images[i] + "_";
    for (const BakedMap& m : bake.result.maps)
      if (m.name.compare(0, prefix.size(), prefix) == 0) set.maps.emplace_back(m.name, &m);
    uv.objects = {plan.receivers[i]};
    set.uvs = uv;
    sets.push_back(std::move(set));
  }
  return sets;
}

}  // namespace

std::string html_report(const LightBake& bake, const std::vector<WrittenFile>& files, const HtmlOptions& o) {
  const json report = json::parse(report_json(bake));
  Page page;
  std::string scripts;
  page.body += "<p>" + html_escape(bake.uvs.message) + "</p>\n";
  page.body += light_figures(report) + plan_section(bake);
  if (report.contains("convergence") && !report["convergence"].empty())
    page.body += convergence_plot({{"irradiance (relative)", report["convergence"]}});
  for (const MapSet& set : light_sets(bake)) page.body += maps_section(page, set, files, o);
  page.body += viewer_part(light_models(bake, o), scripts);
  page.body += warnings_section(bake.warnings) + files_section(files, o);
  return document(o.title.empty() ? "kiln bake (lighting)" : o.title, page, scripts);
}

namespace {

std::string param_figures(const json& r) {
  static const char* keys[] = {"method", "uv_set", "triangles", "charts", "width", "height", "utilization",
                               "stretch_l2", "stretch_linf", "angle_distortion", "flipped", "overlaps",
                               "seam_ratio", "seam_length", "degenerate_triangles", "objects_kept",
                               "nonmanifold_edges", "split_charts", "merged_charts", "pack"};
  std::string s = "<h2>Figures</h2>\n<table class=\"figures\">\n";
  for (const char* k : keys)
    if (r.contains(k))
      s += "<tr><th class=\"name\">" + std::string(k) + "</th><td id=\"" + k + "\">" + html_escape(value_text(r[k])) + "</td></tr>\n";
  if (r.contains("seconds")) s += "<tr><th class=\"name\">seconds</th><td>" + flat(r["seconds"]) + "</td></tr>\n";
  return s + "</table>\n";
}

std::string atlas_section(const Model& model, const ParamResult& result) {
  TempDir tmp;
  const fs::path p = tmp.path() / "atlas.png";
  write_param_preview(model, result, p);
  const std::vector<uint8_t> bytes = read_bytes(p);
  return "<h2>The atlas</h2>\n<p>" + std::string(result.projection ? "Objects" : "Charts") +
         " in distinct colours, UV set " + std::to_string(result.uv_set) + ".</p>\n<figure class=\"map\"><img class=\"atlas\" alt=\"atlas\" src=\"data:image/png;base64," +
         base64(bytes) + "\" style=\"max-width:100%;image-rendering:pixelated\"></figure>\n";
}

}  // namespace

std::string html_report(const Model& model, const ParamResult& result, const ParamOptions& options,
                        const std::vector<std::string>& inputs, const HtmlOptions& o) {
  const json report = json::parse(param_report_json(result, options, model, inputs));
  Page page;
  page.body += "<p>input: " + html_escape(report["input"].is_string() ? report["input"].get<std::string>() : report["input"].dump()) + "</p>\n";
  page.body += param_figures(report) + atlas_section(model, result);
  page.body += warnings_section(result.warnings);
  return document(o.title.empty() ? "kiln param" : o.title, page, "");
}

void write_html_report(const std::filesystem::path& path, const std::string& html) {
  write_text_atomically(path, html, "the HTML report");
}

}  // namespace kiln
