#include "test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "kiln/mesh/weld.h"

namespace kiln::test {

namespace {
struct TempRoot {
  std::filesystem::path path;
  TempRoot() {
    path = std::filesystem::temp_directory_path() / ("kiln-test-" + std::to_string(getpid()));
    std::filesystem::create_directories(path);
  }
  ~TempRoot() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};
TempRoot& temp_root() {
  static TempRoot root;
  return root;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

std::filesystem::path data_dir() { return KILN_TEST_DATA; }

std::filesystem::path temp_dir(const std::string& name) {
  auto p = temp_root().path / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string shell_quote(const std::filesystem::path& path) {
  // Built by append: GCC 12 warns falsely (-Wrestrict) on "'" + string + "'".
  std::string quoted = "'";
  quoted.append(path.string()).append("'");
  return quoted;
}

Run run_kiln(const std::string& args) {
  static int counter = 0;
  auto dir = temp_root().path / "runs";
  std::filesystem::create_directories(dir);
  auto out = dir / ("out" + std::to_string(counter) + ".txt");
  auto err = dir / ("err" + std::to_string(counter++) + ".txt");
  std::string cmd = std::string("'") + KILN_BINARY + "' " + args + " </dev/null >'" + out.string() + "' 2>'" +
                    err.string() + "'";
  int status = std::system(cmd.c_str());
  Run r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

Model unit_square(int cuts, unsigned seed) {
  std::mt19937 rng(seed);
  // Below a quarter cell, so no quad turns non-convex and no triangle folds over its neighbour.
  std::uniform_real_distribution<double> jitter(-0.24, 0.24);
  std::bernoulli_distribution flip(0.5);
  Object o;
  o.name = "square";
  int n = cuts + 1;
  double h = 1.0 / cuts;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      double x = i * h, y = j * h;
      if (i > 0 && i < cuts) x += jitter(rng) * h;
      if (j > 0 && j < cuts) y += jitter(rng) * h;
      o.positions.push_back({x, y, 0});
    }
  CornerAttribute<Vec2> uv;
  for (const Vec3& p : o.positions) uv.values.push_back({p.x, p.y});
  for (int j = 0; j < cuts; ++j)
    for (int i = 0; i < cuts; ++i) {
      uint32_t a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      if (flip(rng)) {
        o.triangles.push_back({a, b, c});
        o.triangles.push_back({a, c, d});
      } else {
        o.triangles.push_back({a, b, d});
        o.triangles.push_back({b, c, d});
      }
    }
  for (auto& t : o.triangles)
    for (uint32_t v : t) uv.index.push_back(v);
  o.uvs.push_back(uv);
  o.normals.values.push_back({0, 0, 1});
  o.normals.index.assign(3 * o.triangles.size(), 0);
  o.source_faces = o.triangles.size();
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

Model uv_sphere(int rings, int segments, double radius) {
  Object o;
  o.name = "sphere";
  o.positions.push_back({0, 0, radius});  // north pole
  for (int r = 1; r < rings; ++r) {
    double phi = M_PI / 2 - M_PI * r / rings;
    for (int s = 0; s < segments; ++s) {
      double theta = -M_PI + 2 * M_PI * s / segments;
      o.positions.push_back({radius * std::cos(phi) * std::cos(theta), radius * std::cos(phi) * std::sin(theta),
                             radius * std::sin(phi)});
    }
  }
  o.positions.push_back({0, 0, -radius});  // south pole
  auto ring = [&](int r, int s) { return uint32_t(1 + (r - 1) * segments + (s % segments)); };
  uint32_t south = uint32_t(o.positions.size() - 1);
  for (int s = 0; s < segments; ++s) o.triangles.push_back({0, ring(1, s), ring(1, s + 1)});
  for (int r = 1; r < rings - 1; ++r)
    for (int s = 0; s < segments; ++s) {
      o.triangles.push_back({ring(r, s), ring(r + 1, s), ring(r + 1, s + 1)});
      o.triangles.push_back({ring(r, s), ring(r + 1, s + 1), ring(r, s + 1)});
    }
  for (int s = 0; s < segments; ++s) o.triangles.push_back({ring(rings - 1, s), south, ring(rings - 1, s + 1)});
  for (const Vec3& p : o.positions) o.normals.values.push_back(normalize(p));
  for (auto& t : o.triangles)
    for (uint32_t v : t) o.normals.index.push_back(v);
  o.source_faces = o.triangles.size();
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

void set_planar_uvs(Object& o) {
  CornerAttribute<Vec2> uv;
  for (const Vec3& p : o.positions) uv.values.push_back({p.x, p.y});
  for (const auto& t : o.triangles)
    for (uint32_t v : t) uv.index.push_back(v);
  o.uvs.assign(1, uv);
}

Object sliver_plane(int n, double delta, const std::function<double(double, double)>& z) {
  Object o;
  o.name = "slivers";
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) o.positions.push_back({double(i) / n, double(j) / n, z(double(i) / n, double(j) / n)});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      double x = (i + 0.5 + delta) / n, y = (j + 0.5 - delta) / n;
      uint32_t m = uint32_t(o.positions.size());
      o.positions.push_back({x, y, z(x, y)});
      o.triangles.insert(o.triangles.end(), {{a, b, m}, {b, c, m}, {a, m, c}, {a, c, d}});
    }
  set_planar_uvs(o);
  return o;
}

Model split_every_corner(Model model) {
  for (Object& o : model.objects) {
    std::vector<Vec3> positions;
    positions.reserve(3 * o.triangles.size());
    for (auto& t : o.triangles)
      for (uint32_t& v : t) {
        positions.push_back(o.positions[v]);
        v = uint32_t(positions.size() - 1);
      }
    o.positions = std::move(positions);  // corner attributes are indexed by corner: unchanged
  }
  return model;
}

Model weld_every_position(Model model) {
  for (Object& o : model.objects) {
    uint32_t count = 0;
    const std::vector<uint32_t> id = weld_positions(o.positions, &count);
    std::vector<Vec3> positions(count);
    for (size_t v = 0; v < id.size(); ++v) positions[id[v]] = o.positions[v];
    for (auto& t : o.triangles)
      for (uint32_t& v : t) v = id[v];
    o.positions = std::move(positions);
  }
  return model;
}

}  // namespace kiln::test
