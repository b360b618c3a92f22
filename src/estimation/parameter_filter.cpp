#include <stdexcept>

#include <akfilc/estimation/parameter_filter.hpp>

namespace akfilc {

namespace {

using Impl = std::variant<ArxParameterFilter<3>, ArxParameterFilter<4>, ArxParameterFilter<5>,
                          ArxParameterFilter<6>, ArxParameterFilter<7>>;

Impl make_impl(const ArxModel& nominal, const ParameterFilterConfig& config) {
  switch (nominal.parameter_count()) {
    case 3:
      return ArxParameterFilter<3>(nominal, config);
    case 4:
      return ArxParameterFilter<4>(nominal, config);
    case 5:
      return ArxParameterFilter<5>(nominal, config);
    case 6:
      return ArxParameterFilter<6>(nominal, config);
    case 7:
      return ArxParameterFilter<7>(nominal, config);
    default:
      throw std::invalid_argument("parameter filter: unsupported ARX orders");
  }
}

}  // namespace

ParameterFilter::ParameterFilter(const ArxModel& nominal, const ParameterFilterConfig& config)
    : na_(nominal.na), nb_(nominal.nb), impl_(make_impl(nominal, config)) {}

void ParameterFilter::begin_trial(const ArxModel& prior, double y0, bool y0_valid) {
  if (prior.na != na_ || prior.nb != nb_) {
    throw std::invalid_argument("parameter filter: prior model has other orders");
  }
  std::visit(
      [&](auto& f) {
        typename std::decay_t<decltype(f)>::Vec theta;
        prior.to_theta(theta.data());
        f.begin_trial(theta, y0, y0_valid);
      },
      impl_);
}

Eigen::VectorXd ParameterFilter::theta_vector() const {
  return std::visit([](const auto& f) { return Eigen::VectorXd(f.theta()); }, impl_);
}

Eigen::MatrixXd ParameterFilter::covariance_matrix() const {
  return std::visit([](const auto& f) { return Eigen::MatrixXd(f.covariance()); }, impl_);
}

Eigen::VectorXd ParameterFilter::qth_vector() const {
  return std::visit([](const auto& f) { return Eigen::VectorXd(f.qth()); }, impl_);
}

}  // namespace akfilc
