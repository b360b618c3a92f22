#pragma once
// What the daemon configuration's tests share: a temporary folder per test (relative paths
// resolve against the configuration's own folder, as in production), loading a text, and the
// paper's reference as CSV.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/simulation/drive_sim.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace akfilc::daemon::config_test {

using namespace akfilc;
using namespace akfilc::daemon;
namespace fs = std::filesystem;

inline std::string source(const std::string& rel) {
  return std::string(AKFILC_SOURCE_DIR) + "/" + rel;
}

// A fresh directory per test, so that relative paths (reference CSV, scenario) resolve against
// the configuration file's own folder as they do in production.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = ::testing::TempDir() + "akfilc-daemon-config-XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) {
      throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
    }
    dir_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  const fs::path& path() const { return dir_; }

 private:
  fs::path dir_;
};

inline DaemonConfig load_text(const std::string& yaml) {
  TempDir dir;
  return load_daemon_config(dir.write("daemon.yaml", yaml));
}

inline std::uint64_t hash_of(const std::string& yaml) {
  return learning_hash(load_text(yaml));
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::invalid_argument("no '" + from + "' in the text");
  return text.replace(at, from.size(), to);
}

// The paper's profile as CSV at full precision: the same samples as `reference: paper`, with
// `bump` added to r(row, 0).
inline std::string paper_csv(int samples, int row = -1, double bump = 0.0) {
  Eigen::MatrixXd r = paper_reference(samples).table();
  if (row >= 0) r(row, 0) += bump;
  std::string out = "x,y\n";
  char buf[64];
  for (int k = 0; k <= samples; ++k) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g\n", r(k, 0), r(k, 1));
    out += buf;
  }
  return out;
}

// Socketcan axes need an explicit model; these are the paper's.
inline constexpr const char* kSocketcanAxes = R"(axes:
  - name: X
    node: 1
    model: {numerator: [0.000691], denominator: [1, -0.9324]}
  - name: Y
    node: 2
    x0: 0.02
    model: {numerator: [0.000980], denominator: [1, -0.9608]}
)";

}  // namespace akfilc::daemon::config_test
