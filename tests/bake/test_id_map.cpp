// id: flat colours per object or material, chosen by majority, padded without blending, stable
// across runs and meshes.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <set>

#include "bake_fixtures.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/error.h"
#include "test_support.h"

namespace kiln {
namespace {

using Rgb = std::array<uint8_t, 3>;

// A triangle strip island: a quad in UV [u0,u1]x[v0,v1] with a slanted right edge (so
// supersampled edge texels are partly covered), lying at z = 0 with positions = (u, v).
Object island(const std::string& name, double u0, double u1, double v0, double v1) {
  Object o;
  o.name = name;
  double slant = 0.07;
  o.positions = {{u0, v0, 0}, {u1, v0, 0}, {u1 - slant, v1, 0}, {u0, v1, 0}};
  o.triangles = {{0, 1, 2}, {0, 2, 3}};
  CornerAttribute<Vec2> uv;
  for (const Vec3& p : o.positions) uv.values.push_back({p.x, p.y});
  o.normals.values = {{0, 0, 1}};
  for (auto& t : o.triangles)
    for (uint32_t v : t) uv.index.push_back(v), o.normals.index.push_back(0);
  o.uvs.push_back(uv);
  return o;
}

Model two_islands(const std::string& a, const std::string& b, double gap_texels, int size) {
  Model m;
  double g = gap_texels / size;
  m.objects.push_back(island(a, 0.1, 0.5 - g / 2, 0.1, 0.9));
  m.objects.push_back(island(b, 0.5 + g / 2, 0.9 + 0.07, 0.1, 0.9));
  return m;
}

// The texel's colour as the file stores it (the map holds linear values of sRGB bytes).
Rgb bytes(const Image& img, int x, int y) {
  const float* p = img.at(x, y);
  Rgb c;
  for (int i = 0; i < 3; ++i) {
    double v = std::clamp(double(p[i]), 0.0, 1.0);
    double e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
    c[i] = uint8_t(std::lround(e * 255));
  }
  return c;
}

TEST(IdMap, ColourIsTheDocumentedHashOfTheName) {
  // FNV-1a 32-bit test vector: "a" -> 0xe40c292c (draft-eastlake-fnv).
  const uint32_t h = 0xe40c292cu;
  const double hue = (h % 24) * 15.0, sat = (h / 24) % 2 ? 0.55 : 0.85, val = (h / 48) % 2 ? 0.7 : 0.95;
  // HSV -> RGB by the textbook sector formula.
  double c = val * sat, hp = hue / 60, x = c * (1 - std::abs(std::fmod(hp, 2.0) - 1)), m = val - c;
  double rgb[6][3] = {{c, x, 0}, {x, c, 0}, {0, c, x}, {0, x, c}, {x, 0, c}, {c, 0, x}};
  Rgb expected;
  for (int i = 0; i < 3; ++i) expected[i] = uint8_t(std::lround((rgb[int(hp)][i] + m) * 255));
  EXPECT_EQ(id_color("a"), expected);
  EXPECT_EQ(id_color("rock"), id_color(std::string("ro") + "ck"));
  EXPECT_NE(id_color("rock"), id_color("tree"));
}

TEST(IdMap, TwoObjectsGiveExactlyTwoColoursWithoutBlends) {
  const int size = 64;
  Model m = two_islands("rock", "tree", 3, size);  // 3 texels apart: the paddings meet
  const Rgb rock = id_color("rock"), tree = id_color("tree");
  ASSERT_NE(rock, tree);
  for (PaddingMode mode : {PaddingMode::Flood, PaddingMode::Jump, PaddingMode::PushPull}) {
    for (int ss : {1, 4, 9}) {
      BakeSettings s;
      s.maps = {MapKind::Id};
      s.width = s.height = size;
      s.supersample = ss;
      s.padding_mode = mode;
      BakeResult r = bake(m, s);
      ASSERT_EQ(r.maps[0].name, "id");
      EXPECT_EQ(r.maps[0].type, PixelType::UInt8);
      EXPECT_EQ(r.maps[0].image.color_space, ColorSpace::sRGB);
      RasterOptions ro;
      ro.width = ro.height = size;
      ro.supersample = ss;
      GBuffer g = rasterize(m, ro);
      std::set<Rgb> covered, all;
      size_t padded = 0;
      for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
          Rgb c = bytes(r.maps[0].image, x, y);
          all.insert(c);
          int votes[2] = {0, 0}, n = 0;
          for (int k = 0; k < ss; ++k)
            if (g.sample(x, y, k).covered()) ++votes[g.sample(x, y, k).object], ++n;
          if (n) {
            covered.insert(c);
            // The majority of the texel's samples (ties: the object met first, here always "rock"
            // as the islands do not share texels).
            EXPECT_EQ(c, votes[1] > votes[0] ? tree : rock) << x << "," << y << " ss " << ss;
          } else if (c != Rgb{0, 0, 0}) {
            ++padded;
          }
        }
      EXPECT_EQ(covered, (std::set<Rgb>{rock, tree}));
      EXPECT_EQ(all, (std::set<Rgb>{rock, tree, Rgb{0, 0, 0}})) << "blended colour, mode " << int(mode);
      EXPECT_GT(padded, 0u);
    }
  }
}

TEST(IdMap, SupersampledTexelTakesTheMajorityObject) {
  // Two objects meet along a slanted line through texel column 8: the texels it crosses hold
  // samples of both, and each takes the object with more of them, never a mix.
  const int size = 16, ss = 9;
  Model m;
  double cut = (8 + 0.3) / size;
  m.objects.push_back(island("left", 0.0, cut + 0.07, 0.0, 1.0));  // slanted right edge
  Object right = island("right", cut, 1.0, 0.0, 1.0);
  m.objects.push_back(right);
  BakeSettings s;
  s.maps = {MapKind::Id};
  s.width = s.height = size;
  s.supersample = ss;
  s.padding = 0;
  BakeResult r = bake(m, s);
  RasterOptions ro;
  ro.width = ro.height = size;
  ro.supersample = ss;
  GBuffer g = rasterize(m, ro);
  size_t mixed = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      int votes[2] = {0, 0};
      for (int k = 0; k < ss; ++k)
        if (g.sample(x, y, k).covered()) ++votes[g.sample(x, y, k).object];
      if (votes[0] && votes[1]) ++mixed;
      if (!votes[0] && !votes[1]) continue;
      Rgb want = id_color(votes[1] > votes[0] ? "right" : "left");
      EXPECT_EQ(bytes(r.maps[0].image, x, y), want) << x << "," << y;
    }
  EXPECT_GT(mixed, 0u);  // the test does exercise texels shared by both objects
}

TEST(IdMap, SameNameSameColourAcrossMeshes) {
  Model a = two_islands("rock", "tree", 4, 32), b = two_islands("bush", "rock", 4, 32);
  BakeSettings s;
  s.maps = {MapKind::Id};
  s.width = s.height = 32;
  BakeResult ra = bake(a, s), rb = bake(b, s);
  // "rock" is the left island in a, the right one in b.
  EXPECT_EQ(bytes(ra.maps[0].image, 8, 16), id_color("rock"));
  EXPECT_EQ(bytes(rb.maps[0].image, 24, 16), id_color("rock"));
  EXPECT_EQ(bytes(rb.maps[0].image, 8, 16), id_color("bush"));
}

TEST(IdMap, MaterialSourceColoursByMaterialName) {
  Model m;
  m.objects.push_back(island("one", 0.1, 0.9, 0.1, 0.9));
  m.objects[0].materials = {0, 1};  // the two triangles of the quad
  m.materials.resize(2);
  m.materials[0].name = "metal", m.materials[1].name = "paint";
  BakeSettings s;
  s.maps = {MapKind::Id};
  s.width = s.height = 32;
  s.id_source = IdSource::Material;
  BakeResult r = bake(m, s);
  std::set<Rgb> seen;
  GBuffer g = test::gbuffer(m, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x)
      if (g.sample(x, y, 0).covered()) {
        Rgb c = bytes(r.maps[0].image, x, y);
        EXPECT_EQ(c, id_color(g.sample(x, y, 0).triangle == 0 ? "metal" : "paint")) << x << "," << y;
        seen.insert(c);
      }
  EXPECT_EQ(seen.size(), 2u);
  EXPECT_EQ(parse_id_source("material"), IdSource::Material);
  EXPECT_THROW(parse_id_source("colour"), Error);
}

TEST(IdMap, WithHighMeshTheHitObjectDecides) {
  // One low plane under two high planes split at x = 0.5: the map shows the high's two names.
  Model low;
  low.objects.push_back(island("plane", 0.0, 1.07, 0.0, 1.0));
  low.objects[0].positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  low.objects[0].uvs[0].values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  Model high;
  high.objects.push_back(island("left_part", 0.0, 0.5, 0.0, 1.0));
  high.objects.push_back(island("right_part", 0.5, 1.0, 0.0, 1.0));
  for (Object& o : high.objects) {
    o.positions[2].x += 0.07;  // straight edges in space: the halves meet at x = 0.5
    for (Vec3& p : o.positions) p.z = 0.001;
  }
  BakeSettings s;
  s.maps = {MapKind::Id};
  s.width = s.height = 32;
  s.high = &high;
  BakeResult r = bake(low, s);
  EXPECT_EQ(r.stats[0].misses, 0u);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x)
      ASSERT_EQ(bytes(r.maps[0].image, x, y), id_color(x < 16 ? "left_part" : "right_part")) << x << "," << y;
}

TEST(IdMap, WrittenFileHoldsTheExactBytes) {
  auto dir = test::temp_dir("id_map_file");
  Model m = two_islands("rock", "tree", 4, 32);
  BakeSettings s;
  s.maps = {MapKind::Id};
  s.width = s.height = 32;
  s.supersample = 4;
  BakeResult r = bake(m, s);
  auto path = write_map(r.maps[0], dir);
  EXPECT_EQ(path.filename(), "id.png");
  Image back = read_image(path);
  ASSERT_EQ(back.channels, 3);
  std::set<Rgb> all;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) all.insert(bytes(back, x, y));
  // The padding reaches the image border here, so there may be no background left.
  all.erase(Rgb{0, 0, 0});
  EXPECT_EQ(all, (std::set<Rgb>{id_color("rock"), id_color("tree")}));
}

}  // namespace
}  // namespace kiln
