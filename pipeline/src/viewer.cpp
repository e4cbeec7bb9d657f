// The three.js glTF viewer (kiln/pipeline/viewer.h). three.js itself comes from the source
// generated at configure time (cmake/KilnViewerScripts.cmake); kiln's own viewer code is below.
#include "kiln/pipeline/viewer.h"

#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "html_text.h"
#include "kiln/mesh/error.h"

namespace kiln {

namespace detail {
extern const bool kThreeAvailable;
extern const char* const kThreeScripts[];
}  // namespace detail

namespace {

using detail::base64;
using detail::html_escape;

std::string mib(size_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / (1024.0 * 1024.0));
  return buf;
}

const char* const kStyle = R"kiln(<style>
.kiln-viewer { font: 13px sans-serif; color: #d8dadc; background: #303438; }
.kiln-viewer .kv-toolbar { padding: 4px 8px; min-height: 20px; }
.kiln-viewer .kv-toolbar label { margin-right: 14px; }
.kiln-viewer .kv-views { display: flex; gap: 4px; }
.kiln-viewer .kv-view { flex: 1; min-width: 0; margin: 0; position: relative; }
.kiln-viewer .kv-view figcaption { position: absolute; left: 8px; top: 4px; pointer-events: none; }
.kiln-viewer canvas { display: block; width: 100%; height: 60vh; }
.kiln-viewer .kv-message { padding: 24px 8px; }
</style>
)kiln";

// kilnViewer(root, sources): sources[i] is model i's .glb in base64, or null when it was left
// out. Background #303438; a hemisphere and a directional light; the camera is framed to the
// model's bounds; cameras of side-by-side models follow each other.
const char* const kViewerJs = R"kiln(
(function () {
  'use strict';
  var BACKGROUND = 0x303438;
  function decode(b64) {
    var s = atob(b64), a = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
    return a.buffer;
  }
  function hashState() {
    var o = {};
    location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
      if (!kv) return;
      var p = kv.split('=');
      o[decodeURIComponent(p[0])] = decodeURIComponent(p[1] || '');
    });
    return { normal: o.normal !== 'off', ao: o.ao !== 'off', lightmap: o.lightmap !== 'off' };
  }
  // Puts `text` in place of the view's canvas.
  function message(el, text) {
    var canvas = el.querySelector('canvas');
    if (canvas) canvas.style.display = 'none';
    var p = document.createElement('p');
    p.className = 'kv-message';
    p.textContent = text;
    el.appendChild(p);
  }
  window.kilnViewer = function (root, sources) {
    var state = hashState();
    var views = [], materials = [], present = { normal: false, ao: false, lightmap: false };
    var pending = 0, syncing = false;
    function renderAll() { views.forEach(function (v) { v.dirty = true; }); }
    function apply() {
      // The light map replaces the viewer's own lights (the scene's light is baked in).
      var baked = present.lightmap && state.lightmap;
      views.forEach(function (v) { v.hemisphere.visible = v.light.visible = !baked; });
      materials.forEach(function (m) {
        var k = m.userData.kilnMaps;
        m.normalMap = state.normal ? k.normal : null;
        m.aoMap = state.ao ? k.ao : null;
        m.lightMap = state.lightmap ? k.lightmap : null;
        m.needsUpdate = true;
      });
      renderAll();
    }
    function toolbar() {
      var bar = root.querySelector('.kv-toolbar');
      [['normal', 'normal map'], ['ao', 'AO'], ['lightmap', 'light map']].forEach(function (t) {
        if (!present[t[0]]) return;
        var label = document.createElement('label'), box = document.createElement('input');
        box.type = 'checkbox';
        box.checked = state[t[0]];
        box.setAttribute('data-map', t[0]);
        box.addEventListener('change', function () { state[t[0]] = box.checked; apply(); });
        label.appendChild(box);
        label.appendChild(document.createTextNode(' ' + t[1]));
        bar.appendChild(label);
      });
    }
    function done() {
      if (--pending > 0) return;
      // Light map intensities are absolute (radiance); shown relative to the brightest, whose
      // brightest texel is 1: an automatic exposure.
      var brightest = 0;
      materials.forEach(function (m) { brightest = Math.max(brightest, m.userData.kilnMaps.intensity || 0); });
      materials.forEach(function (m) {
        var k = m.userData.kilnMaps;
        if (k.lightmap) m.lightMapIntensity = k.intensity / brightest;
      });
      toolbar();
      apply();
      root.setAttribute('data-kv-loaded', 'true');
    }
    function collect(gltf, v) {
      var lightmaps = [];
      gltf.scene.traverse(function (o) {
        if (!o.isMesh) return;
        (Array.isArray(o.material) ? o.material : [o.material]).forEach(function (m) {
          var geometry = o.geometry;
          if (!m.userData.kilnMaps) {
            m.userData.kilnMaps = { normal: m.normalMap || null, ao: m.aoMap || null, lightmap: null };
            materials.push(m);
          }
          var k = m.userData.kilnMaps;
          if (k.normal) present.normal = true;
          if (k.ao) present.ao = true;
          // r111's GLTFLoader keeps MOZ_lightmap in userData.gltfExtensions without using it.
          var ext = m.userData.gltfExtensions && m.userData.gltfExtensions.MOZ_lightmap;
          if (ext && ext.index !== undefined) {
            present.lightmap = true;
            lightmaps.push(gltf.parser.getDependency('texture', ext.index).then(function (tex) {
              // kiln writes light maps as 8-bit sRGB PNGs (README, glTF assets: Light bakes).
              tex.encoding = THREE.sRGBEncoding;
              tex.needsUpdate = true;
              k.lightmap = tex;
              k.intensity = ext.intensity !== undefined ? ext.intensity : 1;
            }));
          }
          // aoMap and lightMap read uv2 (TEXCOORD_1); with one UV set, the maps are in TEXCOORD_0.
          if ((k.ao || ext) && !geometry.attributes.uv2 && geometry.attributes.uv)
            geometry.setAttribute('uv2', new THREE.BufferAttribute(geometry.attributes.uv.array, 2));
        });
      });
      return Promise.all(lightmaps);
    }
    function frame(v, object) {
      var box = new THREE.Box3().setFromObject(object);
      var center = box.getCenter(new THREE.Vector3());
      var radius = Math.max(box.getSize(new THREE.Vector3()).length() / 2, 1e-6);
      // The bounding sphere fits the narrower of the two fields of view.
      var half = v.camera.fov * Math.PI / 360;
      half = Math.min(half, Math.atan(Math.tan(half) * v.camera.aspect));
      var distance = radius / Math.sin(half) * 1.15;
      v.camera.near = distance / 100;
      v.camera.far = distance * 10;
      v.camera.position.copy(center).add(new THREE.Vector3(0.45, 0.35, 1).normalize().multiplyScalar(distance));
      v.camera.updateProjectionMatrix();
      v.controls.target.copy(center);
      v.controls.update();
      v.light.position.copy(center).add(new THREE.Vector3(1, 2, 1.5).normalize().multiplyScalar(distance));
      v.light.target.position.copy(center);
    }
    function resize(v) {
      var w = v.canvas.clientWidth, h = v.canvas.clientHeight;
      if (w === v.width && h === v.height) return;
      v.width = w; v.height = h;
      v.renderer.setSize(w, h, false);
      v.camera.aspect = w / Math.max(h, 1);
      v.camera.updateProjectionMatrix();
      v.dirty = true;
    }
    function tick() {
      views.forEach(function (v) {
        resize(v);
        if (v.dirty && v.loaded) { v.renderer.render(v.scene, v.camera); v.dirty = false; }
      });
      requestAnimationFrame(tick);
    }
    if (typeof THREE === 'undefined' || !THREE.GLTFLoader || !THREE.OrbitControls) {
      root.querySelectorAll('.kv-view').forEach(function (el) {
        message(el, 'three.js was not available when kiln was built (apt install libjs-three, then rebuild): no 3D view.');
      });
      return;
    }
    sources.forEach(function (src, i) {
      if (!src) return;
      var canvas = root.querySelector('canvas[data-model="' + i + '"]');
      var v = { canvas: canvas, dirty: true, loaded: false };
      v.renderer = new THREE.WebGLRenderer({ canvas: canvas, antialias: true, preserveDrawingBuffer: true });
      v.renderer.setPixelRatio(window.devicePixelRatio || 1);
      v.renderer.gammaOutput = true;
      v.renderer.gammaFactor = 2.2;
      v.scene = new THREE.Scene();
      v.scene.background = new THREE.Color(BACKGROUND);
      v.hemisphere = new THREE.HemisphereLight(0xffffff, 0x404040, 0.3);
      v.scene.add(v.hemisphere);
      v.light = new THREE.DirectionalLight(0xffffff, 0.55);
      v.scene.add(v.light);
      v.scene.add(v.light.target);
      v.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
      v.controls = new THREE.OrbitControls(v.camera, canvas);
      v.controls.addEventListener('change', function () {
        v.dirty = true;
        if (syncing) return;
        syncing = true;
        views.forEach(function (o) {
          if (o === v || !o.loaded) return;
          o.camera.position.copy(v.camera.position);
          o.controls.target.copy(v.controls.target);
          o.controls.update();
        });
        syncing = false;
      });
      views.push(v);
      pending++;
      resize(v);
      new THREE.GLTFLoader().parse(decode(src), '', function (gltf) {
        v.scene.add(gltf.scene);
        frame(v, gltf.scene);
        collect(gltf, v).then(function () { v.loaded = true; done(); }, function (e) {
          console.error('kiln viewer: light map: ' + e);
          v.loaded = true;
          done();
        });
      }, function (e) {
        console.error('kiln viewer: ' + (e && e.message ? e.message : e));
        message(canvas.parentNode, 'could not load the model: ' + (e && e.message ? e.message : e));
        done();
      });
    });
    requestAnimationFrame(tick);
  };
})();
)kiln";

std::vector<uint8_t> read_bytes(const std::filesystem::path& file, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw Error(file.string() + ": no such file");
  std::ifstream in(file, std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(file.string() + ": cannot read " + what);
  return bytes;
}

std::string mime_type(const std::string& uri, const std::string& declared) {
  if (!declared.empty()) return declared;
  std::string ext = std::filesystem::path(uri).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  return "application/octet-stream";
}

// Replaces every relative uri of `list` (buffers, images) with a data: URI of the file's bytes.
void inline_uris(nlohmann::json& gltf, const char* list, const std::filesystem::path& dir,
                 const std::filesystem::path& file) {
  if (!gltf.contains(list) || !gltf[list].is_array()) return;
  for (auto& item : gltf[list]) {
    if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) continue;
    std::string uri = item["uri"].get<std::string>();
    if (uri.rfind("data:", 0) == 0) continue;
    // Relative URIs kiln writes are plain file names; decode %XX escapes all the same.
    std::string path;
    for (size_t i = 0; i < uri.size(); ++i) {
      if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
          std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
        path += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
        i += 2;
      } else {
        path += uri[i];
      }
    }
    std::string declared = item.contains("mimeType") && item["mimeType"].is_string() ? item["mimeType"].get<std::string>() : "";
    std::vector<uint8_t> bytes;
    try {
      bytes = read_bytes(dir / path, std::string(list) + " file");
    } catch (const Error&) {
      throw Error(file.string() + ": " + list + " uri '" + uri + "': no such file beside it");
    }
    item["uri"] = "data:" + (std::strcmp(list, "buffers") == 0 ? std::string("application/octet-stream") : mime_type(uri, declared)) +
                  ";base64," + base64(bytes);
  }
}

}  // namespace

ViewerModel read_viewer_model(const std::filesystem::path& file, const std::string& label) {
  std::vector<uint8_t> bytes = read_bytes(file, "glTF");
  ViewerModel model{label, {}};
  if (bytes.size() >= 12 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
    model.glb = std::move(bytes);
    return model;
  }
  nlohmann::json gltf = nlohmann::json::parse(bytes.begin(), bytes.end(), nullptr, false);
  if (gltf.is_discarded() || !gltf.is_object() || !gltf.contains("asset"))
    throw Error(file.string() + ": not a glTF file (neither a .glb nor glTF JSON with an asset)");
  inline_uris(gltf, "buffers", file.parent_path(), file);
  inline_uris(gltf, "images", file.parent_path(), file);
  std::string text = gltf.dump();
  model.glb.assign(text.begin(), text.end());
  return model;
}

bool viewer_available() { return detail::kThreeAvailable; }

std::string viewer_scripts() {
  std::string out = kStyle;
  if (detail::kThreeAvailable) {
    const char* const* chunk = detail::kThreeScripts;
    while (*chunk) {
      out += "<script>\n";
      for (; *chunk; ++chunk) out += *chunk;
      out += "\n</script>\n";
      ++chunk;  // past the script's nullptr
    }
  }
  out += "<script>";
  out += kViewerJs;
  out += "</script>\n";
  return out;
}

std::string viewer_section(const std::vector<ViewerModel>& models, const ViewerOptions& options) {
  std::string html = "<div class=\"kiln-viewer\">\n<div class=\"kv-toolbar\"></div>\n<div class=\"kv-views\">\n";
  std::string sources = "[";
  for (size_t i = 0; i < models.size(); ++i) {
    const ViewerModel& m = models[i];
    html += "<figure class=\"kv-view\"><figcaption>" + html_escape(m.label) + "</figcaption>";
    if (m.glb.size() > options.max_embedded_bytes) {
      html += "<p class=\"kv-message\">" + html_escape(m.label) + ": " + mib(m.glb.size()) +
              ", over the viewer's " + mib(options.max_embedded_bytes) +
              " embedding limit: left out of the page.</p>";
      sources += "null";
    } else {
      html += "<canvas data-model=\"" + std::to_string(i) + "\"></canvas>";
      sources += '"';
      sources += base64(m.glb);
      sources += '"';
    }
    html += "</figure>\n";
    if (i + 1 < models.size()) sources += ",";
  }
  sources += "]";
  html += "</div>\n</div>\n";
  html += "<script>kilnViewer(document.currentScript.previousElementSibling, " + sources + ");</script>\n";
  return html;
}

std::string viewer_page(const std::vector<ViewerModel>& models, const ViewerOptions& options,
                        const std::string& title) {
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                     html_escape(title) + "</title>\n";
  html += viewer_scripts();
  html +=
      "<style>html, body { margin: 0; background: #303438; }\n"
      ".kiln-viewer canvas { height: calc(100vh - 28px); }</style>\n";
  html += "</head>\n<body>\n";
  html += viewer_section(models, options);
  html += "</body>\n</html>\n";
  return html;
}

}  // namespace kiln
