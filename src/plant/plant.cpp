#include <algorithm>
#include <cmath>
#include <numbers>

#include <akfilc/plant/plant.hpp>

namespace akfilc {

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  auto splitmix = [](std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31U);
  };
  return splitmix(splitmix(splitmix(seed) ^ a) ^ b);
}

namespace {
// Stream tags, so that the variation stream never coincides with a trial's noise stream.
constexpr std::uint64_t kVariationStream = 0xFFFF'FFFF'0000'0001ULL;
}  // namespace

AxisPlant::AxisPlant(AxisPlantConfig config, std::uint64_t seed, int axis_index)
    : config_(std::move(config)), seed_(seed), axis_index_(axis_index) {}

AxisTrialParameters AxisPlant::parameters(int trial, int random_steps) const {
  const PlantVariation& v = config_.variation;
  // Random walks: the sum of `trial` steps from the axis's variation stream. Recomputed from the
  // start each time so that trial i's plant does not depend on which trials ran before.
  double rw_a = 0.0;
  double rw_b = 0.0;
  double rw_o = 0.0;
  if (v.rw_a > 0.0 || v.rw_b > 0.0 || v.rw_offset > 0.0) {
    std::mt19937_64 rng(mix_seed(seed_, static_cast<std::uint64_t>(axis_index_), kVariationStream));
    std::normal_distribution<double> n01(0.0, 1.0);
    for (int i = 1; i <= std::min(trial, random_steps); ++i) {
      rw_a += v.rw_a * n01(rng);
      rw_b += v.rw_b * n01(rng);
      rw_o += v.rw_offset * n01(rng);
    }
  }
  AxisTrialParameters p;
  p.gain_factor = (1.0 - v.wear * trial) * (1.0 + rw_b);
  double f = 1.0;
  if (v.pole_period > 0.0) {
    f += v.pole_amplitude * std::sin(2.0 * std::numbers::pi * trial / v.pole_period);
  }
  f *= 1.0 + rw_a;
  // Keep every pole inside the unit circle, whatever the wander asks for.
  const double radius = config_.tf.spectral_radius();
  if (radius > 0.0 && f * radius > 0.9999) f = 0.9999 / radius;
  if (f < 0.0) f = 0.0;
  p.pole_factor = f;
  const auto& a0 = config_.tf.a();
  const auto& b0 = config_.tf.b();
  p.a.resize(a0.size());
  p.b.resize(b0.size());
  double fj = 1.0;
  for (std::size_t j = 0; j < a0.size(); ++j) {
    fj *= f;  // poles scaled by f: a_j -> a_j f^j
    p.a[j] = a0[j] * fj;
  }
  for (std::size_t j = 0; j < b0.size(); ++j) p.b[j] = b0[j] * p.gain_factor;
  p.offset = config_.offset + v.drift * trial + rw_o;
  return p;
}

PlantSample AxisPlant::begin_trial(int trial) {
  trial_ = trial;
  params_ = parameters(trial);
  x_hist_.assign(params_.a.size(), config_.x0);
  u_hist_.assign(params_.b.size(), 0.0);
  delayed_.assign(static_cast<std::size_t>(config_.delay), 0.0);
  lagged_ = 0.0;
  rng_.seed(
      mix_seed(seed_, static_cast<std::uint64_t>(axis_index_), static_cast<std::uint64_t>(trial)));
  normal_.reset();
  return {measure(), x_hist_.front()};
}

PlantSample AxisPlant::step(double u_cmd) {
  // The actuator: lag, then the delay line; what comes out is what the mechanics receive.
  lagged_ = config_.actuator_lag * lagged_ + (1.0 - config_.actuator_lag) * u_cmd;
  double u = lagged_;
  if (!delayed_.empty()) {
    u = delayed_.back();
    for (std::size_t j = delayed_.size() - 1; j > 0; --j) delayed_[j] = delayed_[j - 1];
    delayed_[0] = lagged_;
  }
  // Shift u(k) into the input history, then x(k+1) from the difference equation.
  for (std::size_t j = u_hist_.size() - 1; j > 0; --j) u_hist_[j] = u_hist_[j - 1];
  u_hist_[0] = u;
  double x_next = 0.0;
  for (std::size_t j = 0; j < params_.a.size(); ++j) x_next += params_.a[j] * x_hist_[j];
  for (std::size_t j = 0; j < params_.b.size(); ++j) x_next += params_.b[j] * u_hist_[j];
  x_next += config_.noise.process_std * normal_(rng_);
  for (std::size_t j = x_hist_.size() - 1; j > 0; --j) x_hist_[j] = x_hist_[j - 1];
  x_hist_[0] = x_next;
  return {measure(), x_next};
}

double AxisPlant::measure() {
  double y = x_hist_.front() + params_.offset + config_.noise.measurement_std * normal_(rng_);
  const double q = config_.noise.encoder_step;
  if (q > 0.0) y = q * std::round(y / q);
  return y;
}

AxisPlantConfig paper_axis(int axis, bool drifting) {
  AxisPlantConfig c;
  if (axis == 0) {
    c.name = "X";
    c.tf = TransferFunction::first_order(0.000691, 0.9324);
    c.x0 = 0.0;
  } else {
    c.name = "Y";
    c.tf = TransferFunction::first_order(0.000980, 0.9608);
    c.x0 = 0.02;
  }
  c.noise = {2e-6, 5e-6, 1e-6};
  if (drifting) {
    c.variation.wear = 0.01;
    c.variation.pole_amplitude = 0.01;
    c.variation.pole_period = 50.0;
    c.variation.drift = 50e-6;
  }
  return c;
}

}  // namespace akfilc
