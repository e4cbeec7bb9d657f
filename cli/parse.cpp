#include "parse.h"

#include <charconv>
#include <cmath>

#include "terminal.h"

namespace kiln::cli {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) items.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return items;
}

Vec3 parse_vec3(const std::string& text, const std::string& flag) {
  auto items = split_list(text);
  Vec3 v;
  bool ok = items.size() == 3;
  for (int i = 0; ok && i < 3; ++i) {
    const char* b = items[i].data();
    const char* e = b + items[i].size();
    auto [ptr, ec] = std::from_chars(b, e, v[i]);
    ok = ec == std::errc() && ptr == e && std::isfinite(v[i]);
  }
  if (!ok) throw UsageError{flag + ": expected three finite numbers x,y,z, got '" + text + "'"};
  return v;
}

}  // namespace kiln::cli
