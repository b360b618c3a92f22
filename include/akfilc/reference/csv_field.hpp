#pragma once
// One text cell of a CSV file as RFC 4180 writes it: quoted when it holds a comma, a quote or a
// line break (quotes doubled), as is otherwise. Every CSV the tools write passes labels through
// this, so that a predictor label such as auto(trend:a1,b1,o) stays one cell in any reader.

#include <string>
#include <string_view>

namespace akfilc {

inline std::string csv_field(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

}  // namespace akfilc
