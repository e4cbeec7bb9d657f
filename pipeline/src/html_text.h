// Text for the HTML pages kiln writes (the bake report, the viewer).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace kiln::detail {

// `s` safe inside HTML text and attribute values (& < > " ').
std::string html_escape(const std::string& s);

// RFC 4648 base64 with padding, for data: URIs.
std::string base64(const std::vector<uint8_t>& bytes);

}  // namespace kiln::detail
