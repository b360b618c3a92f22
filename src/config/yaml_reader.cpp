#include <cmath>
#include <filesystem>
#include <sstream>

#include <akfilc/config/yaml_reader.hpp>

namespace akfilc {

ConfigError::ConfigError(const std::string& file, int line, const std::string& key,
                         const std::string& what)
    : std::runtime_error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                         (key.empty() ? std::string() : key + ": ") + what),
      file_(file),
      line_(line),
      key_(key) {}

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::describe() const {
  std::ostringstream s;
  if (lo <= -1e308 && hi >= 1e308) return "a finite number";
  if (hi >= 1e308) {
    s << "a number " << (lo_open ? "> " : ">= ") << lo;
    return s.str();
  }
  s << "a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
  return s.str();
}

YamlMap::YamlMap(const YAML::Node& node, std::string path, std::shared_ptr<const std::string> file)
    : node_(node), path_(std::move(path)), file_(std::move(file)) {}

YamlMap YamlMap::load_file(const std::string& path) {
  auto file = std::make_shared<const std::string>(path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path, 0, "", "cannot read the file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, e.mark.is_null() ? 0 : e.mark.line + 1, "", "invalid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ConfigError(path, 1, "", "the top level must be a mapping of keys");
  return YamlMap(root, "", file);
}

int YamlMap::line() const {
  const auto m = node_.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

std::string YamlMap::directory() const {
  return std::filesystem::path(*file_).parent_path().string();
}

std::string YamlMap::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int YamlMap::line_of(const std::string& key) const {
  for (const auto& kv : node_) {
    // A key can be any node (`? [a, b]`), and as<std::string>() throws YAML::BadConversion for
    // one that is not a scalar, which would replace the ConfigError being reported.
    if (kv.first.IsScalar() && kv.first.Scalar() == key) {
      const auto m = kv.first.Mark();
      return m.is_null() ? line() : m.line + 1;
    }
  }
  return line();
}

void YamlMap::fail(const std::string& key, const std::string& what) const {
  throw ConfigError(*file_, line_of(key), key_path(key), what);
}

void YamlMap::fail_here(const std::string& what) const {
  throw ConfigError(*file_, line(), path_, what);
}

bool YamlMap::has(const std::string& key) const {
  const YAML::Node& n = node_;
  return n[key].IsDefined() && !n[key].IsNull();
}

bool YamlMap::is_map(const std::string& key) const {
  const YAML::Node& n = node_;
  return n[key].IsDefined() && n[key].IsMap();
}

YAML::Node YamlMap::get(const std::string& key) {
  used_.insert(key);
  const YAML::Node& n = node_;  // the const operator[] never inserts a key
  return n[key];
}

namespace {
std::string shown(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}
}  // namespace

double YamlMap::number(const std::string& key, Range range) {
  if (!has(key)) fail(key, "missing (expected " + range.describe() + ")");
  return number(key, 0.0, range);
}

double YamlMap::number(const std::string& key, double fallback, Range range) {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  double v = 0.0;
  bool ok = n.IsScalar();
  if (ok) {
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok || !range.contains(v)) fail(key, "expected " + range.describe() + ", got " + shown(n));
  return v;
}

long YamlMap::integer(const std::string& key, long fallback, long lo, long hi) {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  long v = 0;
  bool ok = n.IsScalar();
  if (ok) {
    try {
      v = n.as<long>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok || v < lo || v > hi) {
    fail(key, "expected a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "], got " + shown(n));
  }
  return v;
}

bool YamlMap::boolean(const std::string& key, bool fallback) {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  try {
    if (n.IsScalar()) return n.as<bool>();
  } catch (const YAML::Exception&) {
  }
  fail(key, "expected true or false, got " + shown(n));
}

std::string YamlMap::string(const std::string& key) {
  if (!has(key)) fail(key, "missing (expected a string)");
  return string(key, "");
}

std::string YamlMap::string(const std::string& key, const std::string& fallback) {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) return fallback;
  if (!n.IsScalar()) fail(key, "expected a string, got " + shown(n));
  return n.Scalar();
}

std::string YamlMap::choice(const std::string& key, const std::string& fallback,
                            const std::vector<std::string>& choices) {
  std::string v = string(key, fallback);
  for (const auto& c : choices) {
    if (c == v) return v;
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "expected one of " + list + ", got '" + v + "'");
}

std::vector<double> YamlMap::numbers(const std::string& key, std::size_t min_size, Range range) {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing (expected a list of numbers)");
  if (!n.IsSequence()) fail(key, "expected a list of numbers, got " + shown(n));
  std::vector<double> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0.0;
    bool ok = n[i].IsScalar();
    if (ok) {
      try {
        v = n[i].as<double>();
      } catch (const YAML::Exception&) {
        ok = false;
      }
    }
    if (!ok || !range.contains(v)) {
      fail(key, "element " + std::to_string(i) + ": expected " + range.describe() + ", got " +
                    shown(n[i]));
    }
    out.push_back(v);
  }
  if (out.size() < min_size)
    fail(key, "expected at least " + std::to_string(min_size) + " element(s)");
  return out;
}

std::optional<YamlMap> YamlMap::map(const std::string& key) {
  const YAML::Node n = get(key);
  if (!n.IsDefined() || n.IsNull()) return std::nullopt;
  if (!n.IsMap()) fail(key, "expected a mapping of keys, got " + shown(n));
  return YamlMap(n, key_path(key), file_);
}

std::vector<YamlMap> YamlMap::list(const std::string& key) {
  const YAML::Node n = get(key);
  std::vector<YamlMap> out;
  if (!n.IsDefined() || n.IsNull()) return out;
  if (!n.IsSequence()) fail(key, "expected a list, got " + shown(n));
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = key_path(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) {
      const auto m = n[i].Mark();
      throw ConfigError(*file_, m.is_null() ? line() : m.line + 1, p,
                        "expected a mapping of keys, got " + shown(n[i]));
    }
    out.emplace_back(n[i], p, file_);
  }
  return out;
}

void YamlMap::finish() const {
  for (const auto& kv : node_) {
    const std::string k = kv.first.Scalar();
    if (!used_.count(k)) {
      const auto m = kv.first.Mark();
      throw ConfigError(*file_, m.is_null() ? line() : m.line + 1, key_path(k), "unknown key");
    }
  }
}

}  // namespace akfilc
