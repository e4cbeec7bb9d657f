// The invariants every loader guarantees before a model reaches the pipeline: finite attribute
// values, indices in range, per-corner attributes of the right size, at least one triangle.
#include <string>

#include "formats.h"
#include "kiln/mesh/error.h"

namespace kiln::detail {

namespace {

const char* bad_kind(double x) { return std::isnan(x) ? "a NaN" : "an infinite"; }

template <class T>
bool finite_value(const T& v, double& bad);
template <>
bool finite_value(const Vec2& v, double& bad) {
  for (double x : {v.x, v.y}) if (!std::isfinite(x)) return bad = x, false;
  return true;
}
template <>
bool finite_value(const Vec3& v, double& bad) {
  for (double x : {v.x, v.y, v.z}) if (!std::isfinite(x)) return bad = x, false;
  return true;
}
template <>
bool finite_value(const Vec4& v, double& bad) {
  for (double x : {v.x, v.y, v.z, v.w}) if (!std::isfinite(x)) return bad = x, false;
  return true;
}

class Checker {
 public:
  Checker(const std::filesystem::path& path, const Object& object)
      : prefix_(path.string() + ": object '" + object.name + "': "), object_(object) {}

  [[noreturn]] void fail(const std::string& message) const { throw Error(prefix_ + message); }

  void run() const {
    const Object& o = object_;
    double bad = 0;
    for (size_t i = 0; i < o.positions.size(); ++i)
      if (!finite_value(o.positions[i], bad)) fail("vertex " + std::to_string(i) + " has " + bad_kind(bad) + " coordinate");
    for (size_t t = 0; t < o.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c)
        if (o.triangles[t][c] >= o.positions.size())
          fail("triangle " + std::to_string(t) + " uses vertex " + std::to_string(o.triangles[t][c]) + " out of range (" +
               std::to_string(o.positions.size()) + " vertices)");
    if (!o.materials.empty()) {
      if (o.materials.size() != o.triangles.size())
        fail(std::to_string(o.materials.size()) + " material indices for " + std::to_string(o.triangles.size()) +
             " triangles");
    }
    attribute(o.normals, "normal");
    for (size_t s = 0; s < o.uvs.size(); ++s) attribute(o.uvs[s], ("UV set " + std::to_string(s) + " value").c_str());
    attribute(o.tangents, "tangent");
    attribute(o.colors, "color");
  }

 private:
  template <class T>
  void attribute(const CornerAttribute<T>& a, const char* what) const {
    if (a.empty()) return;
    if (a.index.size() != 3 * object_.triangles.size())
      fail(std::string(what) + " indices: " + std::to_string(a.index.size()) + " for " +
           std::to_string(object_.triangles.size()) + " triangles");
    double bad = 0;
    for (size_t i = 0; i < a.values.size(); ++i)
      if (!finite_value(a.values[i], bad)) fail(std::string(what) + " " + std::to_string(i) + " has " + bad_kind(bad) + " component");
    for (size_t i = 0; i < a.index.size(); ++i)
      if (a.index[i] >= a.values.size())
        fail(std::string(what) + " index " + std::to_string(a.index[i]) + " of triangle " + std::to_string(i / 3) +
             " out of range (" + std::to_string(a.values.size()) + " values)");
  }

  std::string prefix_;
  const Object& object_;
};

}  // namespace

void check_model(const Model& model, const std::filesystem::path& path) {
  size_t triangles = 0;
  for (const Object& o : model.objects) {
    Checker(path, o).run();
    triangles += o.triangles.size();
  }
  if (triangles == 0) throw Error(path.string() + ": no triangles");
  for (size_t i = 0; i < model.materials.size(); ++i) {
    double bad = 0;
    const Material& m = model.materials[i];
    if (!finite_value(m.base_color, bad) || !finite_value(m.emissive, bad) || !std::isfinite(m.emissive_strength))
      throw Error(path.string() + ": material '" + m.name + "' has " + bad_kind(bad) + " factor");
  }
  for (const Object& o : model.objects) {
    for (size_t t = 0; t < o.materials.size(); ++t) {
      int32_t m = o.materials[t];
      if (m != kNoMaterial && (m < 0 || size_t(m) >= model.materials.size()))
        throw Error(path.string() + ": object '" + o.name + "': triangle " + std::to_string(t) + " uses material " +
                    std::to_string(m) + " out of range (" + std::to_string(model.materials.size()) + " materials)");
    }
    double bad = 0;
    for (double x : o.transform.m)
      if (!std::isfinite(x)) bad = x;
    if (bad != 0) throw Error(path.string() + ": object '" + o.name + "' has " + bad_kind(bad) + " transform");
  }
}

}  // namespace kiln::detail
