// Material textures: reading their images and sampling them as glTF says (see texture.h).
#include "kiln/raster/texture.h"

#include <cmath>
#include <utility>

#include "kiln/mesh/error.h"
#include "pixel_encoding.h"

namespace kiln {

namespace {

Wrap wrap_of(TextureWrap w) {
  switch (w) {
    case TextureWrap::ClampToEdge: return Wrap::Clamp;
    case TextureWrap::MirroredRepeat: return Wrap::Mirror;
    case TextureWrap::Repeat:
    default: return Wrap::Repeat;
  }
}

// glTF's data textures (metallicRoughness, normal, occlusion) hold the file's values as they are;
// the readers sRGB-decode a file tagged sRGB or untagged (PNG's default), so that is undone.
void keep_stored_values(Image& image) {
  if (image.color_space != ColorSpace::sRGB) return;
  const int c = image.channels;
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    if (detail::has_alpha(c) && int(i % c) == c - 1) continue;
    image.pixels[i] = float(detail::srgb_encode(image.pixels[i]));
  }
  image.color_space = ColorSpace::Linear;
}

std::string image_label(const Model& model, const TextureSlot& slot) {
  if (slot.embedded >= 0 && size_t(slot.embedded) < model.images.size())
    return "embedded image '" + model.images[size_t(slot.embedded)].name + "'";
  if (slot.embedded >= 0) return "embedded image " + std::to_string(slot.embedded);
  return "image '" + slot.uri + "'";
}

}  // namespace

UvTransform uv_transform(const TextureSlot& slot) {
  // TextureSlot::transform_uv is affine: read its matrix off three points.
  const Vec2 o = slot.transform_uv({0, 0}), eu = slot.transform_uv({1, 0}), ev = slot.transform_uv({0, 1});
  UvTransform t;
  if (!slot.has_transform()) return t;
  t.a = eu.x - o.x, t.b = ev.x - o.x, t.c = o.x;
  t.d = eu.y - o.y, t.e = ev.y - o.y, t.f = o.y;
  return t;
}

SampleOptions sample_options(const TextureSlot& slot, Filter filter) {
  SampleOptions o;
  o.filter = slot.nearest ? Filter::Nearest : filter;
  o.wrap_u = wrap_of(slot.wrap_u);
  o.wrap_v = wrap_of(slot.wrap_v);
  o.transform = uv_transform(slot);
  return o;
}

std::string texture_name(const Model& model, const Material& material, const TextureSlot& slot,
                         const std::string& role) {
  std::string file = model.source.empty() ? std::string("model") : model.source.string();
  return file + ": material '" + material.name + "': " + role + " " + image_label(model, slot);
}

Image read_texture(const Model& model, const Material& material, const TextureSlot& slot, const std::string& role) {
  const std::string name = texture_name(model, material, slot, role);
  if (slot.empty()) throw Error(name + ": no image");
  Image image;
  if (slot.embedded >= 0) {
    if (size_t(slot.embedded) >= model.images.size()) throw Error(name + ": the model holds no such image");
    const EmbeddedImage& e = model.images[size_t(slot.embedded)];
    image = decode_image(e.bytes, name, e.mime_type);
  } else {
    if (slot.uri.rfind("data:", 0) == 0 || slot.uri.find("://") != std::string::npos)
      throw Error(name + ": the URI is not a file kiln can read");
    std::filesystem::path p = slot.uri;
    if (p.is_relative() && !model.source.empty()) p = model.source.parent_path() / p;
    try {
      image = read_image(p);
    } catch (const Error& e) {
      throw Error(name + ": " + e.what());
    }
  }
  if (image.empty() || image.width < 1 || image.height < 1 || image.channels < 1) throw Error(name + ": empty image");
  if (role != "baseColor" && role != "emissive") keep_stored_values(image);
  for (float v : image.pixels)
    if (!std::isfinite(v)) throw Error(name + ": has a non-finite texel");
  return image;
}

std::vector<TextureInfo> describe_textures(const Model& model) {
  std::vector<TextureInfo> out;
  for (const Material& m : model.materials)
    for (auto [slot, role] : {std::pair{&m.base_color_texture, "baseColor"},
                              std::pair{&m.metallic_roughness_texture, "metallicRoughness"},
                              std::pair{&m.normal_texture, "normal"}, std::pair{&m.occlusion_texture, "occlusion"},
                              std::pair{&m.emissive_texture, "emissive"}}) {
      if (slot->empty()) continue;
      TextureInfo info{m.name, role, image_label(model, *slot), slot->uv_set, slot->has_transform(), 0, 0, 0, ""};
      try {
        const Image img = read_texture(model, m, *slot, role);
        info.width = img.width, info.height = img.height, info.channels = img.channels;
      } catch (const Error& e) {
        info.error = e.what();
      }
      out.push_back(std::move(info));
    }
  return out;
}

}  // namespace kiln
