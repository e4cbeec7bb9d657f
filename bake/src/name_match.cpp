// Low/high object matching by name or explicit pairs (see name_match.h).
#include "name_match.h"

#include <map>

#include "kiln/mesh/error.h"

namespace kiln::detail {

namespace {
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
std::string strip(const std::string& s, const std::string& suffix) {
  return ends_with(s, suffix) ? s.substr(0, s.size() - suffix.size()) : s;
}
}  // namespace

ObjectMatch match_objects(const Model& low, const Model& high, const std::vector<std::pair<std::string, std::string>>& pairs) {
  ObjectMatch m;
  m.low_mask.assign(low.objects.size(), ~0u);
  m.high_mask.assign(high.objects.size(), ~0u);

  // For each low object, the high objects it bakes from (empty: unmatched).
  std::vector<std::vector<size_t>> wanted(low.objects.size());
  auto find_high = [&](const std::string& name) {
    std::vector<size_t> found;
    for (size_t h = 0; h < high.objects.size(); ++h)
      if (high.objects[h].name == name) found.push_back(h);
    return found;
  };
  for (const auto& [l, h] : pairs) {
    bool low_found = false;
    for (size_t i = 0; i < low.objects.size(); ++i)
      if (low.objects[i].name == l) {
        low_found = true;
        auto f = find_high(h);
        if (f.empty()) throw Error("object pair " + l + "=" + h + ": the high mesh has no object named '" + h + "'");
        wanted[i].insert(wanted[i].end(), f.begin(), f.end());
      }
    if (!low_found) throw Error("object pair " + l + "=" + h + ": the low mesh has no object named '" + l + "'");
  }
  if (pairs.empty()) {
    for (size_t i = 0; i < low.objects.size(); ++i) {
      const std::string& name = low.objects[i].name;
      if (!ends_with(name, "_low")) continue;
      std::string base = strip(name, "_low");
      auto f = find_high(base + "_high");
      if (f.empty()) f = find_high(base);
      wanted[i] = f;
    }
  }

  // Groups: distinct sets of high objects.
  std::map<std::vector<size_t>, unsigned> groups;
  for (size_t i = 0; i < low.objects.size(); ++i)
    if (!wanted[i].empty()) groups.emplace(wanted[i], 0u);
  if (groups.empty()) {
    if (pairs.empty()) {
      bool any_low = false;
      for (const Object& o : low.objects) any_low = any_low || ends_with(o.name, "_low");
      if (any_low) m.warnings.push_back("no high object matches the _low objects by name: every object bakes from the whole high mesh");
    }
    return m;
  }
  if (groups.size() > 32) throw Error("more than 32 distinct low/high object pairs in one run");
  unsigned bit = 0;
  for (auto& [set, mask] : groups) mask = 1u << bit++;
  std::fill(m.high_mask.begin(), m.high_mask.end(), 0u);
  for (auto& [set, mask] : groups)
    for (size_t h : set) m.high_mask[h] |= mask;
  for (size_t i = 0; i < low.objects.size(); ++i) {
    if (wanted[i].empty()) {
      if (low.objects[i].has_uvs())
        m.warnings.push_back("low object '" + low.objects[i].name + "' matches no high object: it bakes from the whole high mesh");
      continue;  // ~0u: sees every group's objects
    }
    m.low_mask[i] = groups[wanted[i]];
    ++m.matched_pairs;
  }
  // A high object no group uses is still seen by unmatched low objects (mask ~0u has every bit),
  // but only if it has some bit: give orphans the top bit that no group uses when there is one.
  for (unsigned& h : m.high_mask)
    if (h == 0) h = bit < 32 ? (1u << bit) : 0u;
  return m;
}

}  // namespace kiln::detail
