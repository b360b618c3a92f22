#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <vector>

#include <akfilc/reference/reference.hpp>

namespace akfilc {

Reference::Reference(Eigen::MatrixXd samples) : r_(std::move(samples)) {
  if (r_.rows() < 2 || r_.cols() < 1) {
    throw std::invalid_argument("a reference needs at least two rows (k = 0..N, N >= 1)");
  }
}

Reference paper_reference(int samples) {
  if (samples < 1) throw std::invalid_argument("paper reference: N must be >= 1");
  Eigen::MatrixXd r(samples + 1, 2);
  constexpr double pi = std::numbers::pi;
  for (int k = 0; k <= samples; ++k) {
    const double h = static_cast<double>(k) / samples;
    r(k, 0) = 0.2 * std::sin(2.0 * pi * h + pi);
    r(k, 1) = 0.01 * h + 0.02 * std::sin(3.0 * pi * h + 0.5 * pi);
  }
  return Reference(std::move(r));
}

namespace {

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (*first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last;
}

}  // namespace

Reference load_reference_csv(const std::string& path, int axes) {
  std::ifstream in(path);
  if (!in) throw ReferenceError(path + ": cannot open reference file");
  std::vector<double> values;
  std::string line;
  int line_no = 0;
  bool seen_data = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(t);
    std::string f;
    while (std::getline(ss, f, ',')) fields.push_back(trim(f));
    if (!t.empty() && t.back() == ',') fields.emplace_back();
    std::vector<double> row(fields.size());
    bool numeric = true;
    for (std::size_t j = 0; j < fields.size(); ++j)
      numeric = numeric && parse_double(fields[j], row[j]);
    if (!numeric && !seen_data) {
      seen_data = true;  // a header line: only the first non-comment line may be one
      continue;
    }
    seen_data = true;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    if (static_cast<int>(fields.size()) != axes) {
      throw ReferenceError(where + "expected " + std::to_string(axes) +
                           " column(s), one per axis, found " + std::to_string(fields.size()));
    }
    for (std::size_t j = 0; j < fields.size(); ++j) {
      double v = 0.0;
      if (!parse_double(fields[j], v)) {
        throw ReferenceError(where + "column " + std::to_string(j + 1) + ": '" + fields[j] +
                             "' is not a number");
      }
      if (!std::isfinite(v)) {
        throw ReferenceError(where + "column " + std::to_string(j + 1) + ": value must be finite");
      }
      values.push_back(v);
    }
  }
  const auto rows = static_cast<Eigen::Index>(values.size() / static_cast<std::size_t>(axes));
  if (rows < 2) {
    throw ReferenceError(path +
                         ": a reference needs at least two data rows (k = 0..N, N >= 1), found " +
                         std::to_string(rows));
  }
  Eigen::MatrixXd r(rows, axes);
  for (Eigen::Index k = 0; k < rows; ++k) {
    for (int j = 0; j < axes; ++j) r(k, j) = values[static_cast<std::size_t>(k * axes + j)];
  }
  return Reference(std::move(r));
}

}  // namespace akfilc
