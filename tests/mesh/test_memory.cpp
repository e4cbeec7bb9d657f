// Large-buffer helpers (kiln/mesh/memory.h): faulting storage in must never touch elements.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "kiln/mesh/memory.h"

namespace kiln {
namespace {

TEST(Memory, ReserveTouchedKeepsTheElements) {
  // touch_pages writes zero bytes: only the storage past size() may see them.
  std::vector<int> v(100000, 7);
  reserve_touched(v, 1 << 20);
  ASSERT_GE(v.capacity(), size_t(1) << 20);
  ASSERT_EQ(v.size(), 100000u);
  for (int x : v) ASSERT_EQ(x, 7);
  std::string s(300000, 'k');
  reserve_touched(s, 1 << 20);
  EXPECT_EQ(s, std::string(300000, 'k'));
}

TEST(Memory, AssignLargeAndResizeTouchedGiveTheSizeAsked) {
  std::vector<float> f{1, 2, 3};
  assign_large(f, 3 << 20, 0.5f);  // above the populate threshold
  ASSERT_EQ(f.size(), size_t(3) << 20);
  for (float x : f) ASSERT_EQ(x, 0.5f);
  UninitializedVector<uint32_t> u;
  resize_touched(u, 5 << 20);
  ASSERT_EQ(u.size(), size_t(5) << 20);
  for (size_t i = 0; i < u.size(); ++i) u[i] = uint32_t(i);  // every page writable
  EXPECT_EQ(u.back(), uint32_t((5 << 20) - 1));
}

TEST(Memory, PageProbesMeasureSomething) {
  for (bool huge : {false, true}) {
    const double us = fresh_2mib_microseconds(huge);
    EXPECT_TRUE(std::isfinite(us)) << huge;
    EXPECT_GT(us, 0.0) << huge;
    EXPECT_LT(us, 1e6) << huge;  // a second for 2 MiB would be a broken clock, not a kernel
  }
}

}  // namespace
}  // namespace kiln
