// The OBJ reader's chunked pre-parse (obj_read.cpp, PlainLines) changes nothing: every OBJ the
// suite holds, every fuzz input and a set of awkward lines load into the same model, bit for
// bit, or fail with the same message, whether the plain lines are parsed ahead in chunks (down
// to one byte, so that every line boundary is a chunk boundary) or not at all.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../../mesh/src/formats.h"
#include "kiln/mesh/error.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

// Everything the reader puts in a model, doubles in hexadecimal (exact).
std::string describe(const Model& m) {
  std::ostringstream s;
  s << std::hexfloat;
  auto vec = [&](const auto& values) {
    for (const auto& v : values) {
      s << '(';
      for (int i = 0; i < int(sizeof(v) / sizeof(double)); ++i) s << reinterpret_cast<const double*>(&v)[i] << ' ';
      s << ')';
    }
    s << '\n';
  };
  auto ids = [&](const auto& values) {
    for (auto v : values) s << v << ' ';
    s << '\n';
  };
  for (const Object& o : m.objects) {
    s << "object " << o.name << " faces " << o.source_faces << '\n';
    vec(o.positions);
    for (const auto& t : o.triangles) s << t[0] << ',' << t[1] << ',' << t[2] << ' ';
    s << '\n';
    ids(o.materials);
    vec(o.normals.values), ids(o.normals.index);
    for (const auto& uv : o.uvs) vec(uv.values), ids(uv.index);
    vec(o.colors.values), ids(o.colors.index);
  }
  for (const Material& mat : m.materials) s << "material " << mat.name << ' ' << mat.base_color.x << '\n';
  for (const std::string& w : m.warnings) s << "warning " << w << '\n';
  return s.str();
}

// The model's description, or the error's message.
std::string outcome(const fs::path& path, const detail::ObjReadOptions& options) {
  try {
    return describe(detail::load_obj(path, options));
  } catch (const Error& e) {
    return std::string("error ") + e.what();
  }
}

void expect_same_with_chunks(const fs::path& path) {
  const std::string whole = outcome(path, {size_t(-1), 0});  // never chunked
  for (size_t chunk : {size_t(1), size_t(7), size_t(64), size_t(4096)})
    EXPECT_EQ(outcome(path, {0, chunk}), whole) << path << " in chunks of " << chunk << " bytes";
}

TEST(ObjChunks, EveryObjInTheSuiteLoadsTheSameInChunks) {
  size_t files = 0;
  for (const fs::path& root : {test::data_dir(), test::data_dir().parent_path() / "fuzz" / "corpus" / "obj"})
    for (const auto& e : fs::recursive_directory_iterator(root))
      if (e.is_regular_file() && e.path().extension() == ".obj" && e.file_size() < (size_t(4) << 20))
        expect_same_with_chunks(e.path()), ++files;
  EXPECT_GE(files, 12u);
}

TEST(ObjChunks, AwkwardLinesLoadTheSameInChunks) {
  const fs::path dir = test::temp_dir("obj-chunks");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"crlf", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvt 0 0\r\nvt 1 0\r\nvt 0 1\r\nf 1/1 2/2 3/3\r\n"},
      {"no_final_newline", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3"},
      {"negative", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"},
      {"continued", "v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 \\\n3\nf 1 \\\nv 2 3\n"},
      {"comment", "v 0 0 0 # origin\nv 1 0 0\nv 0 1 0\nf 1 2 3 # tri\n"},
      {"colors", "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
      {"forms", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\nf 1//1 2//1 3//1\nf 1/1 2 3/1\n"},
      {"quad", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"},
      {"leading_zero", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 01 2 3\n"},
      {"plus", "v +1 0 0\nv 1 0 0\nv 0 1 0\nf +1 2 3\n"},
      {"indented", "  v 0 0 0\n\tv 1 0 0\nv 0 1 0\n  f 1 2 3\n"},
      {"groups", "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\ng b\nv 0 0 1\nf 1 2 4\no a\nf 2 3 4\n"},
      {"forward_index", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n"},
      {"out_of_range_uv", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n"},
      {"nan", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"},
      {"huge", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n"},
      {"index_too_big", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n"},
      {"trailing_backslash", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 \\"},
      {"blank_and_junk", "\n\nv 0 0 0\nvx 1\nv 1 0 0\nv 0 1 0\n\nf 1 2 3\ns off\n"},
  };
  for (const auto& [name, text] : cases) expect_same_with_chunks(test::write_file(dir / (name + ".obj"), text));
}

// Files made by random edits of a small valid one (characters an OBJ line is made of, inserted,
// deleted or replaced), so that lines the cases above did not think of meet the pre-parse too.
TEST(ObjChunks, RandomlyEditedFilesLoadTheSameInChunks) {
  const std::string seed =
      "mtllib none.mtl\no a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0 0.5 0.5 0.5\nvt 0 0\nvt 1 0\nvt 0 1\n"
      "vn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1\nf 2//1 4//1 3//1\ng b\nf -4 -3 -2\nf 1 2 4 3\ns 1\n";
  const std::string alphabet = "vf/-+ .#\\\n\r\t0123456789eEnai";
  const fs::path dir = test::temp_dir("obj-chunks-random");
  std::mt19937 rng(20261225);
  size_t loaded = 0;
  for (int i = 0; i < 1000; ++i) {
    std::string text = seed;
    const int edits = 1 + int(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const size_t at = rng() % (text.size() + 1);
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0: text.insert(text.begin() + at, c); break;
        case 1: if (at < text.size()) text.erase(at, 1); break;
        default: if (at < text.size()) text[at] = c;
      }
    }
    const fs::path path = test::write_file(dir / ("edit" + std::to_string(i) + ".obj"), text);
    const std::string whole = outcome(path, {size_t(-1), 0});
    loaded += whole.rfind("error ", 0) != 0;
    for (size_t chunk : {size_t(1), size_t(16)})
      ASSERT_EQ(outcome(path, {0, chunk}), whole) << "edit " << i << " in chunks of " << chunk << ":\n" << text;
  }
  // 286 of the 1000 load (the rest fail, with the same message either way): the plain lines are
  // exercised, not only the errors.
  EXPECT_GE(loaded, 200u);
}

}  // namespace
}  // namespace kiln
