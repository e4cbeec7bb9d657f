// The small helpers every module shares: whole-file reads, glTF TRS matrices, stage timers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/mesh/timer.h"
#include "kiln/mesh/trs.h"
#include "test_support.h"

namespace kiln {
namespace {

TEST(ReadFile, ReturnsEveryByteUntranslated) {
  const std::string text("a\r\nb\0c\n", 7);
  auto path = test::write_file(test::temp_dir("read-file") / "bytes.bin", text);
  EXPECT_EQ(read_file(path), text);
  std::string out;
  EXPECT_EQ(read_file(path, out), ReadStatus::Ok);
  EXPECT_EQ(out, text);
}

TEST(ReadFile, EmptyFileIsEmpty) {
  auto path = test::write_file(test::temp_dir("read-file") / "empty.txt", "");
  EXPECT_EQ(read_file(path), "");
}

TEST(ReadFile, MissingFileNamesIt) {
  const auto path = test::temp_dir("read-file") / "missing.txt";
  std::string out = "stale";
  EXPECT_EQ(read_file(path, out), ReadStatus::CannotOpen);
  EXPECT_TRUE(out.empty());
  try {
    read_file(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": cannot open file");
  }
}

TEST(ReadFile, DirectoryIsAReadError) {
  std::string out;
  EXPECT_EQ(read_file(test::temp_dir("read-file"), out), ReadStatus::ReadError);
}

TEST(TrsMatrix, IdentityValuesGiveExactlyTheIdentity) {
  const double t[3] = {0, 0, 0}, r[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
  Mat4 m;
  m(0, 1) = 5;
  ASSERT_TRUE(trs_matrix(t, r, s, m));
  EXPECT_TRUE(m.is_identity());
}

TEST(TrsMatrix, TranslateRotateScaleInThatOrder) {
  // 90 degrees about z, given unnormalized: (x, y, z) -> (-y, x, z); then scale applies first.
  const double t[3] = {1, 2, 3}, r[4] = {0, 0, 2 * std::sqrt(0.5), 2 * std::sqrt(0.5)}, s[3] = {2, 3, 4};
  Mat4 m;
  ASSERT_TRUE(trs_matrix(t, r, s, m));
  Vec3 p = transform_point(m, {1, 1, 1});  // scaled (2, 3, 4), rotated (-3, 2, 4), moved
  EXPECT_NEAR(p.x, -2, 1e-12);
  EXPECT_NEAR(p.y, 4, 1e-12);
  EXPECT_NEAR(p.z, 7, 1e-12);
}

TEST(TrsMatrix, ZeroQuaternionIsRefusedAndLeavesTheMatrix) {
  const double t[3] = {1, 2, 3}, r[4] = {0, 0, 0, 0}, s[3] = {1, 1, 1};
  Mat4 m;
  EXPECT_FALSE(trs_matrix(t, r, s, m));
  EXPECT_TRUE(m.is_identity());
}

TEST(Stopwatch, CountsUpFromStartAndRestart) {
  Stopwatch w;
  const double a = w.seconds();
  EXPECT_GE(a, 0.0);
  EXPECT_GE(w.seconds(), a);
  w.restart();
  EXPECT_GE(w.seconds(), 0.0);
}

}  // namespace
}  // namespace kiln
