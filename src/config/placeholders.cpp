// Placeholders: values a shipped example marks as site-specific (node ids, scales, the nominal
// model, limits), which the loader refuses until someone has measured and written them in.
#include <string>
#include <vector>

#include <akfilc/config/yaml_reader.hpp>

namespace akfilc {

namespace {

struct Placeholder {
  int line = 0;
  std::string key;
  std::string what;  ///< the text after the marker: what to measure
};

void collect(const YAML::Node& node, const std::string& path, std::string_view marker,
             std::vector<Placeholder>& out) {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string key = kv.first.Scalar();
      collect(kv.second, path.empty() ? key : path + "." + key, marker, out);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      collect(node[i], path + "[" + std::to_string(i) + "]", marker, out);
  } else if (node.IsScalar() && node.Scalar().starts_with(marker)) {
    std::string what = node.Scalar().substr(marker.size());
    const auto first = what.find_first_not_of(" :-");
    what = first == std::string::npos ? "a value for this machine" : what.substr(first);
    const auto mark = node.Mark();
    out.push_back({mark.is_null() ? 0 : mark.line + 1, path, what});
  }
}

}  // namespace

void YamlMap::refuse_placeholders(std::string_view marker) const {
  std::vector<Placeholder> found;
  collect(node_, path_, marker, found);
  if (found.empty()) return;
  std::string what = "not measured yet (" + std::string(marker) + "): " + found[0].what;
  if (found.size() > 1) {
    what += "; " + std::to_string(found.size()) + " values in all are still to be measured:";
    for (const Placeholder& p : found) {
      what += "\n  " + file() + ":" + std::to_string(p.line) + ": " + p.key + ": " + p.what;
    }
  }
  throw ConfigError(file(), found[0].line, found[0].key, what);
}

}  // namespace akfilc
