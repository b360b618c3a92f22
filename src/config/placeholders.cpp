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

// Far deeper than any setting; it bounds the walk's recursion, so that a file nested thousands
// of levels deep is refused instead of overflowing the stack.
constexpr int kMaxDepth = 64;

// False once a node lies deeper than kMaxDepth; `deep` then names it.
bool collect(const YAML::Node& node, const std::string& path, std::string_view marker,
             std::vector<Placeholder>& out, int depth, Placeholder& deep) {
  if (depth > kMaxDepth) {
    const auto mark = node.Mark();
    deep = {mark.is_null() ? 0 : mark.line + 1, path, ""};
    return false;
  }
  if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      if (!collect(kv.second, path.empty() ? key : path + "." + key, marker, out, depth + 1, deep))
        return false;
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (!collect(node[i], path + "[" + std::to_string(i) + "]", marker, out, depth + 1, deep))
        return false;
    }
  } else if (node.IsScalar() && node.Scalar().starts_with(marker)) {
    std::string what = node.Scalar().substr(marker.size());
    const auto first = what.find_first_not_of(" :-");
    what = first == std::string::npos ? "a value for this machine" : what.substr(first);
    const auto mark = node.Mark();
    out.push_back({mark.is_null() ? 0 : mark.line + 1, path, what});
  }
  return true;
}

}  // namespace

void YamlMap::refuse_placeholders(std::string_view marker) const {
  std::vector<Placeholder> found;
  Placeholder deep;
  if (!collect(node_, path_, marker, found, 0, deep)) {
    throw ConfigError(
        file(), deep.line, deep.key.substr(0, 200),
        "nested more than " + std::to_string(kMaxDepth) + " levels deep, which no setting is");
  }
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
