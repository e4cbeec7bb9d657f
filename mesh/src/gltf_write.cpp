// glTF 2.0 writer (.gltf + .bin, or self-contained .glb), after the Khronos glTF 2.0
// specification: section 3.6 (buffers, accessors; POSITION min/max are required), 3.7 (meshes),
// 4.4 (GLB container: 12-byte header, JSON chunk padded with spaces, BIN chunk padded with zeros).
//
// The JSON is built with nlohmann (not tinygltf's writer, which writes images and buffers itself
// and not atomically). kiln's corners carry separate attribute indices; glTF vertices carry one
// value of each attribute, so every distinct (position, normal, tangent, color, uv...) index
// tuple of a primitive becomes one glTF vertex (a hash map welds identical tuples).
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "formats.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"

namespace kiln::detail {
namespace {

using json = nlohmann::ordered_json;

constexpr int kArrayBuffer = 34962;         // bufferView target for vertex attributes
constexpr int kElementArrayBuffer = 34963;  // ... for indices
constexpr int kFloat = 5126, kUnsignedShort = 5123, kUnsignedInt = 5125;
constexpr size_t kMaxUvSets = 4;  // glTF viewers commonly support two; more is rare

// Slots of a corner's attribute tuple: position, normal, tangent, color, uv sets.
constexpr size_t kSlots = 4 + kMaxUvSets;
using Key = std::array<uint32_t, kSlots>;
struct KeyHash {
  size_t operator()(const Key& k) const {
    uint64_t h = 1469598103934665603ull;  // FNV-1a over the 32-bit indices
    for (uint32_t v : k) h = (h ^ v) * 1099511628211ull;
    return size_t(h);
  }
};

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// RFC 3986 percent-encoding of a relative path (keeps '/' and the unreserved/sub-delim set).
std::string percent_encode(const std::string& path) {
  static const char* kHex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : path) {
    if (std::isalnum(c) || std::strchr("-._~/!$&'()*+,;=:@", c)) {
      out += char(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

void write_bytes(const std::filesystem::path& tmp, const std::filesystem::path& shown, const void* data, size_t size) {
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  if (!out) throw Error(shown.string() + ": cannot open for writing");
  out.write(static_cast<const char*>(data), std::streamsize(size));
  out.close();
  if (!out) throw Error(shown.string() + ": write failed");
}

void put_u32(std::vector<unsigned char>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}

class Writer {
 public:
  Writer(const Model& model, const std::filesystem::path& path, const GltfTextures& textures)
      : model_(model), path_(path), file_(path.string()), textures_(textures) {
    glb_ = lower(path.extension().string()) == ".glb";
    out_dir_ = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  }

  void write() {
    if (model_.triangle_count() == 0) throw Error(file_ + ": nothing to write: the model has no triangles");
    doc_["asset"] = {{"version", "2.0"}, {"generator", "kiln"}};
    doc_["scene"] = 0;
    write_materials();
    json nodes = json::array();
    for (size_t i = 0; i < model_.objects.size(); ++i) {
      const Object& o = model_.objects[i];
      if (o.triangles.empty()) continue;
      check_object(o, i);
      json node = {{"name", o.name}, {"mesh", meshes_.size()}};
      Mat4 transform = o.transform;
      std::optional<Object> framed = with_tangent_frame(o);
      meshes_.push_back(mesh(framed ? *framed : o, transform));
      for (double v : transform.m)
        if (!std::isfinite(v)) fail(o, "transform is not finite");
      if (!transform.is_identity()) node["matrix"] = transform.m;
      nodes.push_back(std::move(node));
    }
    json scene_nodes = json::array();
    for (size_t i = 0; i < nodes.size(); ++i) scene_nodes.push_back(i);
    doc_["scenes"] = json::array({{{"nodes", scene_nodes}}});
    doc_["nodes"] = std::move(nodes);
    doc_["meshes"] = meshes_;
    doc_["materials"] = materials_;
    if (!textures_json_.empty()) {
      if (!samplers_.empty()) doc_["samplers"] = samplers_;
      doc_["textures"] = textures_json_;
      doc_["images"] = images_;
    }
    doc_["accessors"] = accessors_;
    doc_["bufferViews"] = views_;
    while (bin_.size() % 4) bin_.push_back(0);
    json buffer = {{"byteLength", bin_.size()}};
    std::filesystem::path bin_path = path_;
    bin_path.replace_extension(".bin");
    if (!glb_) buffer["uri"] = percent_encode(bin_path.filename().string());
    doc_["buffers"] = json::array({buffer});
    // Every extension kiln writes is optional (none in extensionsRequired): a viewer without
    // it still shows the asset.
    if (!extensions_used_.empty()) doc_["extensionsUsed"] = json(std::vector<std::string>(extensions_used_.begin(), extensions_used_.end()));

    // Invalid UTF-8 in names must not abort the write: replace it.
    if (glb_) {
      std::string text = doc_.dump(-1, ' ', false, json::error_handler_t::replace);
      while (text.size() % 4) text += ' ';
      std::vector<unsigned char> out;
      out.reserve(12 + 8 + text.size() + 8 + bin_.size());
      uint64_t total = 12 + 8 + text.size() + 8 + bin_.size();
      if (total > std::numeric_limits<uint32_t>::max()) throw Error(file_ + ": GLB would exceed 4 GB");
      put_u32(out, 0x46546C67);  // "glTF"
      put_u32(out, 2);
      put_u32(out, uint32_t(total));
      put_u32(out, uint32_t(text.size()));
      put_u32(out, 0x4E4F534A);  // "JSON"
      out.insert(out.end(), text.begin(), text.end());
      put_u32(out, uint32_t(bin_.size()));
      put_u32(out, 0x004E4942);  // "BIN\0"
      out.insert(out.end(), bin_.begin(), bin_.end());
      write_atomically(path_, [&](const std::filesystem::path& tmp) { write_bytes(tmp, path_, out.data(), out.size()); });
    } else {
      std::string text = doc_.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
      for (const auto& [file, bytes] : image_files_)
        write_atomically(file, [&](const std::filesystem::path& tmp) { write_bytes(tmp, file, bytes.data(), bytes.size()); });
      write_atomically(bin_path, [&](const std::filesystem::path& tmp) {
        write_bytes(tmp, bin_path, bin_.data(), bin_.size());
      });
      write_atomically(path_, [&](const std::filesystem::path& tmp) { write_bytes(tmp, path_, text.data(), text.size()); });
    }
  }

 private:
  // A copy of `o` with MikkTSpace tangents in its normal map's UV set when one of its
  // materials has a normal map and it has no tangents of its own (nothing otherwise): glTF
  // viewers would otherwise generate their own, in a frame the map may not have been made in.
  std::optional<Object> with_tangent_frame(const Object& o) const {
    if (!o.tangents.empty()) return std::nullopt;
    int uv_set = -1;
    if (o.materials.empty()) uv_set = normal_map_uv_set(default_material_);
    for (size_t t = 0; t < o.materials.size() && uv_set < 0; ++t)
      uv_set = normal_map_uv_set(o.materials[t] == kNoMaterial ? default_material_ : o.materials[t]);
    if (uv_set < 0 || !o.has_uvs(uv_set)) return std::nullopt;
    Object copy = o;
    if (copy.normals.empty()) compute_vertex_normals(copy);
    compute_tangents(copy, uv_set);
    return copy;
  }

  [[noreturn]] void fail(const Object& o, const std::string& what) const {
    throw Error(file_ + ": object '" + o.name + "': " + what);
  }

  template <class T>
  void check_attribute(const Object& o, const CornerAttribute<T>& a, const char* what) const {
    if (a.empty()) return;
    if (a.index.size() != 3 * o.triangles.size())
      fail(o, std::string(what) + " has " + std::to_string(a.index.size()) + " corner indices for " +
                  std::to_string(o.triangles.size()) + " triangles");
    for (uint32_t i : a.index)
      if (i >= a.values.size())
        fail(o, std::string(what) + " index " + std::to_string(i) + " out of range (" + std::to_string(a.values.size()) +
                    " values)");
  }

  void check_object(const Object& o, size_t) const {
    for (const auto& t : o.triangles)
      for (uint32_t v : t)
        if (v >= o.positions.size())
          fail(o, "vertex index " + std::to_string(v) + " out of range (" + std::to_string(o.positions.size()) +
                      " positions)");
    check_attribute(o, o.normals, "normal");
    check_attribute(o, o.tangents, "tangent");
    check_attribute(o, o.colors, "color");
    for (const auto& uv : o.uvs) check_attribute(o, uv, "uv");
    if (!o.materials.empty() && o.materials.size() != o.triangles.size())
      fail(o, std::to_string(o.materials.size()) + " material entries for " + std::to_string(o.triangles.size()) +
                  " triangles");
    for (int32_t m : o.materials)
      if (m != kNoMaterial && (m < 0 || size_t(m) >= model_.materials.size()))
        fail(o, "material index " + std::to_string(m) + " out of range (" + std::to_string(model_.materials.size()) +
                    " materials)");
  }

  // Appends bytes as a new bufferView (4-byte aligned, as every accessor component needs).
  size_t add_view(const void* data, size_t size, int target) {
    while (bin_.size() % 4) bin_.push_back(0);
    size_t offset = bin_.size();
    const auto* p = static_cast<const unsigned char*>(data);
    bin_.insert(bin_.end(), p, p + size);
    json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", size}};
    if (target) view["target"] = target;
    views_.push_back(std::move(view));
    return views_.size() - 1;
  }

  size_t add_accessor(const void* data, size_t size, int component, size_t count, const char* type, int target) {
    size_t view = add_view(data, size, target);
    accessors_.push_back({{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}});
    return accessors_.size() - 1;
  }

  float to_float(const Object& o, double v, const char* what) const {
    float f = float(v);
    if (!std::isfinite(f)) fail(o, std::string(what) + " value " + std::to_string(v) + " is not a finite float");
    return f;
  }

  // Model materials, plus a default one for triangles without (always, if the model has none).
  void write_materials() {
    bool need_default = model_.materials.empty();
    for (const Object& o : model_.objects) {
      if (o.triangles.empty()) continue;
      if (o.materials.empty()) need_default = true;
      for (int32_t m : o.materials) need_default |= m == kNoMaterial;
    }
    reserve_image_names();
    for (size_t i = 0; i < model_.materials.size(); ++i)
      materials_.push_back(material(model_.materials[i], textures_.for_material(i)));
    default_material_ = -1;
    if (need_default) {
      Material d;
      d.name = "default";
      d.metallic = 0;  // kiln's own material is dielectric (glTF's default is metal)
      default_material_ = int32_t(materials_.size());
      materials_.push_back(material(d, textures_.for_material(model_.materials.size())));
    }
  }

  // The image files this write refers to in the output directory (kiln's maps, a source's own
  // files), so that embedded images written beside a .gltf do not take their names.
  void reserve_image_names() {
    if (glb_) return;
    const std::filesystem::path dir = std::filesystem::absolute(out_dir_).lexically_normal();
    auto reserve = [&](const std::filesystem::path& p) {
      if (p.empty()) return;
      std::filesystem::path abs = std::filesystem::absolute(p).lexically_normal();
      if (abs.parent_path() == dir) used_names_.insert(lower(abs.filename().string()));
    };
    auto reserve_set = [&](const GltfTextures& t) {
      for (const auto* p : {&t.base_color, &t.normal, &t.occlusion, &t.metallic_roughness, &t.emissive, &t.lightmap})
        reserve(*p);
    };
    reserve_set(textures_);
    for (const GltfTextures& t : textures_.per_material) reserve_set(t);
    for (const Material& m : model_.materials)
      for (const TextureSlot* s : {&m.base_color_texture, &m.metallic_roughness_texture, &m.emissive_texture,
                                   &m.normal_texture, &m.occlusion_texture})
        if (std::optional<std::filesystem::path> f = slot_file(*s)) reserve(*f);
    std::filesystem::path bin = path_;
    reserve(bin.replace_extension(".bin"));
    reserve(path_);
  }

  // The file a slot's URI names (relative to the model's source file); none for embedded images
  // and for URLs.
  std::optional<std::filesystem::path> slot_file(const TextureSlot& slot) const {
    const std::string& own = slot.uri;
    if (own.empty() || own.rfind("data:", 0) == 0 || own.find("://") != std::string::npos) return std::nullopt;
    std::filesystem::path p(own);
    if (p.is_relative() && !model_.source.empty()) p = model_.source.parent_path() / p;
    return p;
  }

  // glTF's two image types, from a MIME type, else the bytes' signature, else a file extension.
  static const char* image_mime(const std::string& mime, const std::string& bytes, const std::string& ext) {
    if (mime == "image/png" || mime == "image/jpeg") return mime == "image/png" ? "image/png" : "image/jpeg";
    if (bytes.size() >= 8 && std::memcmp(bytes.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
    if (bytes.size() >= 3 && std::memcmp(bytes.data(), "\xff\xd8\xff", 3) == 0) return "image/jpeg";
    if (bytes.empty() && mime.empty()) {
      if (ext == ".png") return "image/png";
      if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
    }
    return nullptr;
  }

  // An image file: a URI relative to the .gltf, or the file's bytes in the .glb. -1 when a file
  // the model itself names (required = false) cannot be used.
  int image_of_file(const std::filesystem::path& file, bool required) {
    std::filesystem::path abs = std::filesystem::absolute(file).lexically_normal();
    const std::string key = "file:" + abs.string();
    auto known = image_of_.find(key);
    if (known != image_of_.end()) return known->second;
    // The type from the file name, else from the bytes; a .gltf refers to the file unread.
    const char* mime = image_mime("", "", lower(file.extension().string()));
    std::string bytes;
    if (glb_ || !mime) {
      if (read_file(file, bytes) != ReadStatus::Ok) bytes.clear();
      if (bytes.empty()) {
        if (!required) return -1;
        throw Error(file_ + ": cannot read texture " + file.string() + (glb_ ? " to embed it" : ""));
      }
      if (!mime) mime = image_mime("", bytes, "");
    }
    if (!mime) {
      if (!required) return -1;
      throw Error(file_ + ": cannot use texture " + file.string() + ": glTF images must be PNG or JPEG");
    }
    json image;
    if (glb_) {
      image = {{"name", file.filename().string()}, {"bufferView", add_view(bytes.data(), bytes.size(), 0)},
               {"mimeType", mime}};
    } else {
      std::filesystem::path dir = std::filesystem::absolute(out_dir_).lexically_normal();
      std::filesystem::path rel = abs.lexically_relative(dir);
      std::string uri = rel.empty() ? abs.generic_string() : rel.generic_string();
      image = {{"uri", percent_encode(uri)}};
    }
    images_.push_back(std::move(image));
    return image_of_[key] = int(images_.size() - 1);
  }

  // A file name for an embedded image written beside a .gltf: its name, sanitized, unique.
  std::string image_file_name(const std::string& name, const char* mime) {
    std::string base;
    for (unsigned char c : name) base += (std::isalnum(c) || c == '-' || c == '_' || c == '.') ? char(c) : '_';
    while (!base.empty() && base.front() == '.') base.erase(base.begin());
    if (base.size() > 64) base.resize(64);
    if (base.empty()) base = "image";
    const std::string ext = std::strcmp(mime, "image/png") == 0 ? ".png" : ".jpg";
    std::string candidate = base + ext;
    for (int n = 2; used_names_.count(lower(candidate)); ++n) candidate = base + "_" + std::to_string(n) + ext;
    used_names_.insert(lower(candidate));
    return candidate;
  }

  // An image of Model::images: embedded again in a .glb, written beside a .gltf. -1 when it is
  // neither PNG nor JPEG.
  int image_of_embedded(int index) {
    const std::string key = "embedded:" + std::to_string(index);
    auto known = image_of_.find(key);
    if (known != image_of_.end()) return known->second;
    if (index < 0 || size_t(index) >= model_.images.size()) return image_of_[key] = -1;
    const EmbeddedImage& e = model_.images[size_t(index)];
    const std::string bytes(e.bytes.begin(), e.bytes.end());
    const char* mime = bytes.empty() ? nullptr : image_mime(e.mime_type, bytes, "");
    if (!mime) return image_of_[key] = -1;
    json image;
    if (glb_) {
      image = {{"name", e.name}, {"bufferView", add_view(bytes.data(), bytes.size(), 0)}, {"mimeType", mime}};
    } else {
      const std::string name = image_file_name(e.name, mime);
      const std::filesystem::path file = out_dir_ / name;
      image_files_.push_back({file, bytes});
      image = {{"name", e.name}, {"uri", percent_encode(name)}};
    }
    images_.push_back(std::move(image));
    return image_of_[key] = int(images_.size() - 1);
  }

  // A texture of image `image` with the slot's sampler (none for kiln's own maps: glTF's default,
  // repeat and linear).
  int texture_of(int image, const TextureSlot* slot) {
    if (image < 0) return -1;
    int sampler = -1;
    if (slot && (slot->nearest || slot->wrap_u != TextureWrap::Repeat || slot->wrap_v != TextureWrap::Repeat)) {
      auto wrap = [](TextureWrap w) {
        return w == TextureWrap::ClampToEdge ? 33071 : w == TextureWrap::MirroredRepeat ? 33648 : 10497;
      };
      json s = {{"magFilter", slot->nearest ? 9728 : 9729}, {"wrapS", wrap(slot->wrap_u)}, {"wrapT", wrap(slot->wrap_v)}};
      if (slot->nearest) s["minFilter"] = 9728;
      auto it = std::find(samplers_.begin(), samplers_.end(), s);
      sampler = int(it - samplers_.begin());
      if (it == samplers_.end()) samplers_.push_back(std::move(s));
    }
    const std::pair<int, int> key{image, sampler};
    auto known = texture_of_.find(key);
    if (known != texture_of_.end()) return known->second;
    json t = {{"source", image}};
    if (sampler >= 0) t["sampler"] = sampler;
    textures_json_.push_back(std::move(t));
    return texture_of_[key] = int(textures_json_.size() - 1);
  }

  // A textureInfo: kiln's map `given` (in UV set `uv_set`) when given, else the material's own
  // texture `slot` with its UV set, sampler and KHR_texture_transform. Null when there is none.
  // `strength` names normalTexture.scale / occlusionTexture.strength.
  json texture_info(const std::filesystem::path& given, int uv_set, const TextureSlot& slot, const char* strength) {
    int index = -1;
    json info;
    if (!given.empty()) {
      index = texture_of(image_of_file(given, true), nullptr);
      info["index"] = index;
      if (uv_set != 0) info["texCoord"] = uv_set;
      return info;
    }
    if (slot.empty()) return nullptr;
    if (slot.embedded >= 0) {
      index = texture_of(image_of_embedded(slot.embedded), &slot);
    } else if (std::optional<std::filesystem::path> f = slot_file(slot)) {
      index = texture_of(image_of_file(*f, false), &slot);
    }
    if (index < 0) return nullptr;
    info["index"] = index;
    if (slot.uv_set != 0) info["texCoord"] = slot.uv_set;
    if (strength && slot.strength != 1.0 && std::isfinite(slot.strength)) info[strength] = slot.strength;
    if (slot.has_transform()) {
      if (!isfinite(slot.offset) || !isfinite(slot.scale) || !std::isfinite(slot.rotation))
        throw Error(file_ + ": a texture transform is not finite");
      json tt;
      if (slot.offset.x != 0 || slot.offset.y != 0) tt["offset"] = {slot.offset.x, slot.offset.y};
      if (slot.rotation != 0) tt["rotation"] = slot.rotation;
      if (slot.scale.x != 1 || slot.scale.y != 1) tt["scale"] = {slot.scale.x, slot.scale.y};
      info["extensions"] = {{"KHR_texture_transform", std::move(tt)}};
      extensions_used_.insert("KHR_texture_transform");
    }
    return info;
  }

  json material(const Material& m, const GltfTextures& t) {
    if (!isfinite(m.base_color) || !isfinite(m.emissive) || !std::isfinite(m.emissive_strength) ||
        !std::isfinite(m.metallic) || !std::isfinite(m.roughness) || !std::isfinite(t.lightmap_intensity) ||
        !std::isfinite(m.alpha_cutoff))
      throw Error(file_ + ": material '" + m.name + "': factor is not finite");
    json out = {{"name", m.name}};
    if (m.double_sided) out["doubleSided"] = true;
    if (m.alpha_mode != AlphaMode::Opaque) out["alphaMode"] = m.alpha_mode == AlphaMode::Mask ? "MASK" : "BLEND";
    if (m.alpha_mode == AlphaMode::Mask && m.alpha_cutoff != 0.5) out["alphaCutoff"] = std::max(0.0, m.alpha_cutoff);
    json pbr;
    Vec4 base = t.base_color.empty() ? m.base_color : Vec4{1, 1, 1, 1};  // a baked map holds the colour
    pbr["baseColorFactor"] = {base.x, base.y, base.z, base.w};
    json tex = texture_info(t.base_color, t.uv_set, m.base_color_texture, nullptr);
    if (!tex.is_null()) pbr["baseColorTexture"] = std::move(tex);
    double metallic = t.metallic_roughness.empty() ? m.metallic : 1.0;
    double roughness = t.metallic_roughness.empty() ? m.roughness : 1.0;
    pbr["metallicFactor"] = std::clamp(metallic, 0.0, 1.0);
    pbr["roughnessFactor"] = std::clamp(roughness, 0.0, 1.0);
    tex = texture_info(t.metallic_roughness, t.uv_set, m.metallic_roughness_texture, nullptr);
    if (!tex.is_null()) pbr["metallicRoughnessTexture"] = std::move(tex);
    out["pbrMetallicRoughness"] = std::move(pbr);
    tex = texture_info(t.normal, t.uv_set, m.normal_texture, "scale");
    if (!tex.is_null()) out["normalTexture"] = std::move(tex);
    tex = texture_info(t.occlusion, t.uv_set, m.occlusion_texture, "strength");
    if (!tex.is_null()) out["occlusionTexture"] = std::move(tex);
    Vec3 emissive = t.emissive.empty() ? m.emissive : Vec3{1, 1, 1};  // the texture alone decides the emission
    double emissive_strength = t.emissive.empty() ? m.emissive_strength : 1.0;
    tex = texture_info(t.emissive, t.uv_set, m.emissive_texture, nullptr);
    if (!tex.is_null()) out["emissiveTexture"] = std::move(tex);
    if (!(emissive == Vec3{})) {
      // glTF's emissiveFactor is at most 1; what lies beyond is KHR_materials_emissive_strength.
      double peak = std::max({emissive.x, emissive.y, emissive.z});
      if (peak > 1) emissive = emissive / peak, emissive_strength *= peak;
      out["emissiveFactor"] = {std::max(0.0, emissive.x), std::max(0.0, emissive.y), std::max(0.0, emissive.z)};
    }
    json extensions = json::object();
    if (emissive_strength != 1.0 && !(emissive == Vec3{})) {
      extensions["KHR_materials_emissive_strength"] = {{"emissiveStrength", emissive_strength}};
      extensions_used_.insert("KHR_materials_emissive_strength");
    }
    if (!t.lightmap.empty()) {
      int index = texture_of(image_of_file(t.lightmap, true), nullptr);
      extensions["MOZ_lightmap"] = {{"index", index}, {"texCoord", t.lightmap_uv_set}, {"intensity", t.lightmap_intensity}};
      extensions_used_.insert("MOZ_lightmap");
    }
    if (!extensions.empty()) out["extensions"] = std::move(extensions);
    return out;
  }

  // The UV set of the normal map of glTF material `material` (an index into materials_), or -1.
  int normal_map_uv_set(int32_t material) const {
    if (material < 0 || size_t(material) >= materials_.size()) return -1;
    const json& m = materials_[size_t(material)];
    if (!m.contains("normalTexture")) return -1;
    return m["normalTexture"].value("texCoord", 0);
  }

  json mesh(const Object& o, Mat4& transform) {
    // Floats carry 24 bits: far from the origin they would destroy a small mesh. Move the
    // offset into the (double precision) node matrix in that case.
    Bounds3 b;
    for (const auto& t : o.triangles)
      for (uint32_t v : t) b.extend(o.positions[v]);
    Vec3 offset{};
    Vec3 c = b.center();
    double far = std::max({std::fabs(c.x), std::fabs(c.y), std::fabs(c.z)});
    if (std::isfinite(far) && far > 1024.0 * std::max(b.diagonal(), 1e-300)) {
      offset = c;
      Mat4 shift;
      shift(0, 3) = c.x, shift(1, 3) = c.y, shift(2, 3) = c.z;
      transform = transform * shift;
    }

    size_t uv_sets = 0;
    while (uv_sets < o.uvs.size() && uv_sets < kMaxUvSets && !o.uvs[uv_sets].empty()) ++uv_sets;
    auto mat_of = [&](size_t t) {
      int32_t m = o.materials.empty() ? kNoMaterial : o.materials[t];
      return m == kNoMaterial ? default_material_ : m;
    };
    // Primitives in order of first appearance of their material.
    std::vector<int32_t> order;
    std::map<int32_t, std::vector<uint32_t>> tris_of;
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      auto [it, fresh] = tris_of.try_emplace(mat_of(t));
      if (fresh) order.push_back(mat_of(t));
      it->second.push_back(uint32_t(t));
    }

    json prims = json::array();
    for (int32_t mat : order) {
      const std::vector<uint32_t>& tris = tris_of[mat];
      std::unordered_map<Key, uint32_t, KeyHash> vertex_of;
      std::vector<Key> vertices;
      std::vector<uint32_t> indices;
      indices.reserve(3 * tris.size());
      for (uint32_t t : tris)
        for (int c = 0; c < 3; ++c) {
          Key k{};
          size_t corner = 3 * size_t(t) + size_t(c);
          k[0] = o.triangles[t][size_t(c)];
          if (!o.normals.empty()) k[1] = o.normals.index[corner];
          if (!o.tangents.empty()) k[2] = o.tangents.index[corner];
          if (!o.colors.empty()) k[3] = o.colors.index[corner];
          for (size_t s = 0; s < uv_sets; ++s) k[4 + s] = o.uvs[s].index[corner];
          auto [it, fresh] = vertex_of.try_emplace(k, uint32_t(vertices.size()));
          if (fresh) vertices.push_back(k);
          indices.push_back(it->second);
        }
      size_t n = vertices.size();

      json attributes;
      std::vector<float> f;
      f.reserve(4 * n);
      std::array<double, 3> lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
      for (const Key& k : vertices) {
        Vec3 p = o.positions[k[0]] - offset;
        for (int i = 0; i < 3; ++i) {
          float v = to_float(o, p[i], "position");
          f.push_back(v);
          lo[size_t(i)] = std::min(lo[size_t(i)], double(v));
          hi[size_t(i)] = std::max(hi[size_t(i)], double(v));
        }
      }
      size_t a = add_accessor(f.data(), f.size() * 4, kFloat, n, "VEC3", kArrayBuffer);
      accessors_[a]["min"] = lo;
      accessors_[a]["max"] = hi;
      attributes["POSITION"] = a;
      if (!o.normals.empty()) {
        f.clear();
        for (const Key& k : vertices) {
          Vec3 v = normalize(o.normals.values[k[1]]);  // glTF requires unit normals
          for (int i = 0; i < 3; ++i) f.push_back(to_float(o, v[i], "normal"));
        }
        attributes["NORMAL"] = add_accessor(f.data(), f.size() * 4, kFloat, n, "VEC3", kArrayBuffer);
      }
      if (!o.tangents.empty()) {
        f.clear();
        for (const Key& k : vertices) {
          const Vec4& v = o.tangents.values[k[2]];
          for (double x : {v.x, v.y, v.z}) f.push_back(to_float(o, x, "tangent"));
          f.push_back(v.w < 0 ? -1.0f : 1.0f);  // the spec allows only a sign
        }
        attributes["TANGENT"] = add_accessor(f.data(), f.size() * 4, kFloat, n, "VEC4", kArrayBuffer);
      }
      for (size_t s = 0; s < uv_sets; ++s) {
        f.clear();
        for (const Key& k : vertices) {
          const Vec2& v = o.uvs[s].values[k[4 + s]];
          f.push_back(to_float(o, v.x, "uv"));
          f.push_back(to_float(o, 1.0 - v.y, "uv"));  // glTF's v points down
        }
        attributes["TEXCOORD_" + std::to_string(s)] = add_accessor(f.data(), f.size() * 4, kFloat, n, "VEC2", kArrayBuffer);
      }
      if (!o.colors.empty()) {
        f.clear();
        for (const Key& k : vertices) {
          const Vec4& v = o.colors.values[k[3]];
          for (double x : {v.x, v.y, v.z, v.w}) f.push_back(to_float(o, x, "color"));
        }
        attributes["COLOR_0"] = add_accessor(f.data(), f.size() * 4, kFloat, n, "VEC4", kArrayBuffer);
      }

      // The largest value of an index type is reserved (primitive restart), hence <= 65535.
      size_t ia;
      if (n <= 65535) {
        std::vector<uint16_t> small(indices.begin(), indices.end());
        ia = add_accessor(small.data(), small.size() * 2, kUnsignedShort, small.size(), "SCALAR", kElementArrayBuffer);
      } else {
        ia = add_accessor(indices.data(), indices.size() * 4, kUnsignedInt, indices.size(), "SCALAR",
                          kElementArrayBuffer);
      }
      json prim = {{"attributes", std::move(attributes)}, {"indices", ia}};
      if (mat >= 0) prim["material"] = mat;
      prims.push_back(std::move(prim));
    }
    return {{"name", o.name}, {"primitives", std::move(prims)}};
  }

  const Model& model_;
  std::filesystem::path path_;
  std::string file_;
  const GltfTextures& textures_;
  bool glb_ = false;
  std::filesystem::path out_dir_;
  json doc_;
  json meshes_ = json::array(), materials_ = json::array(), accessors_ = json::array(), views_ = json::array();
  json images_ = json::array(), textures_json_ = json::array(), samplers_ = json::array();
  std::map<std::string, int> image_of_;             // "file:<abs path>" or "embedded:<index>"
  std::map<std::pair<int, int>, int> texture_of_;   // (image, sampler)
  std::set<std::string> used_names_;                // lower-case file names in the .gltf's directory
  std::vector<std::pair<std::filesystem::path, std::string>> image_files_;  // embedded images beside a .gltf
  std::set<std::string> extensions_used_;
  std::vector<unsigned char> bin_;
  int32_t default_material_ = -1;
};

}  // namespace

void write_gltf(const Model& model, const std::filesystem::path& path, const GltfTextures& textures) {
  Writer(model, path, textures).write();
}

}  // namespace kiln::detail
