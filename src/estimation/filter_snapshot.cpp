#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Core>

#include <akfilc/estimation/filter_snapshot.hpp>

namespace akfilc {

double FilterSnapshot::theta_std(int p) const noexcept {
  // P follows theta in the raw layout, column-major: P(p, p) is at np + p (np + 1).
  const int np = parameter_count();
  const double var = raw[static_cast<std::size_t>(np) +
                         static_cast<std::size_t>(p) * static_cast<std::size_t>(np + 1)];
  return std::sqrt(std::max(var, 0.0));
}

TrialEstimate FilterSnapshot::estimate() const {
  const int np = parameter_count();
  TrialEstimate t;
  t.model = model();
  t.covariance = Eigen::Map<const Eigen::MatrixXd>(raw.data() + np, np, np);
  return t;
}

std::vector<double> FilterSnapshot::parameter_state() const {
  return {raw.begin(), raw.begin() + raw_size()};
}

void FilterSnapshot::set_persisted(const std::vector<double>& filter,
                                   const std::vector<double>& state_filter) {
  if (filter.size() != static_cast<std::size_t>(raw_size()))
    throw std::invalid_argument("stored filter state has another size");
  if (state_filter.size() != 2)
    throw std::invalid_argument("stored state-filter state has another size");
  std::copy(filter.begin(), filter.end(), raw.begin());
  qx = state_filter[0];
  rx = state_filter[1];
}

}  // namespace akfilc
