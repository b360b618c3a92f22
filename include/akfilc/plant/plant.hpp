#pragma once
// The plant simulator: what the simulated drive node emulates (spec section 2).
//
// Per axis and trial i, with the ARX coefficients of the axis's transfer function:
//
//     x(k+1) = sum_j a_j,i x(k+1-j) + sum_j b_j,i u(k+1-j) + w(k),   w ~ N(0, sigma_w^2)
//     y(k)   = Q( x(k) + o_i + v(k) ),                                v ~ N(0, sigma_v^2)
//
// Q rounds to the encoder step. Every trial starts homed: x(<=0) = x0, u(<0) = 0.
// Variation from trial to trial (each optional):
//     gain wear      b_i = b_0 (1 - wear i) (1 + rw_b(i))
//     pole wander    poles scaled by f_i = (1 + amp_a sin(2 pi i / period_a)) (1 + rw_a(i)),
//                    i.e. a_j,i = a_j,0 f_i^j (for one pole: a_i = a_0 f_i), kept inside the
//                    unit circle
//     sensor drift   o_i = o_0 + drift i + rw_o(i)
// rw_*(i) are random walks (sum of i Gaussian steps; relative for a and b, metres for o).
// What the controller's model never has (the robustness cases of spec section 9), optional:
//     actuator lag   the plant receives ua(k) = c ua(k-1) + (1 - c) u(k) instead of u(k)
//     delay          ... and that d samples late: ua(k - d)
// The noise of trial i comes from its own stream, seeded from (seed, axis, i), so that every
// method of an experiment, and a trial replayed over the bus, sees the same noise.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <akfilc/plant/transfer_function.hpp>

namespace akfilc {

struct PlantVariation {
  double wear = 0.0;            ///< relative gain loss per trial
  double pole_amplitude = 0.0;  ///< amp_a, relative
  double pole_period = 0.0;     ///< period_a in trials; 0: no wander
  double drift = 0.0;           ///< sensor offset change per trial [m]
  double rw_a = 0.0;            ///< random-walk step std of the pole scale, relative per trial
  double rw_b = 0.0;            ///< random-walk step std of the gain, relative per trial
  double rw_offset = 0.0;       ///< random-walk step std of the offset [m per trial]
};

struct PlantNoise {
  double process_std = 0.0;      ///< sigma_w [m]
  double measurement_std = 0.0;  ///< sigma_v [m]
  double encoder_step = 0.0;     ///< quantisation step [m]; 0: none
};

struct AxisPlantConfig {
  std::string name = "X";
  TransferFunction tf = TransferFunction::first_order(0.000691, 0.9324);
  double offset = 0.0;  ///< o_0 [m]
  double x0 = 0.0;      ///< homed position [m]
  PlantVariation variation;
  PlantNoise noise;
  double actuator_lag = 0.0;  ///< c in [0, 1): ua(k) = c ua(k-1) + (1 - c) u(k)
  int delay = 0;              ///< d: pure input delay in samples
};

/// The true plant of one axis during one trial.
struct AxisTrialParameters {
  std::vector<double> a;
  std::vector<double> b;
  double offset = 0.0;
  double gain_factor = 1.0;  ///< b_i / b_0
  double pole_factor = 1.0;  ///< f_i
};

/// One position sample: what the encoder reports and where the axis really is.
struct PlantSample {
  double measured = 0.0;  ///< y(k) [m], with offset, noise and quantisation
  double position = 0.0;  ///< x(k) [m]
};

class AxisPlant {
 public:
  AxisPlant(AxisPlantConfig config, std::uint64_t seed, int axis_index);

  /// The true parameters of trial i (deterministic in seed, axis, i).
  AxisTrialParameters parameters(int trial) const { return parameters(trial, trial); }
  /// Trial i's parameters with only the random walks' first `random_steps` steps: (i + 1, i) is
  /// trial i+1's plant as far as it can be known after trial i (no step yet to come).
  AxisTrialParameters parameters(int trial, int random_steps) const;
  /// Homes the axis, sets trial i's plant and noise stream, returns y(0).
  PlantSample begin_trial(int trial);
  /// Applies u(k) for one sample and returns y(k+1).
  PlantSample step(double u);

  const AxisPlantConfig& config() const { return config_; }
  int trial() const { return trial_; }

 private:
  double measure();

  AxisPlantConfig config_;
  std::uint64_t seed_;
  int axis_index_;
  int trial_ = -1;
  AxisTrialParameters params_;
  std::vector<double> x_hist_;   // x(k), x(k-1), ...
  std::vector<double> u_hist_;   // u(k-1), u(k-2), ...
  std::vector<double> delayed_;  // ua(k-1) .. ua(k-d), the delay line
  double lagged_ = 0.0;          // ua(k-1)
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

/// A fixed seed mixer (splitmix64) so that streams for (seed, axis, trial) are independent.
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b);

/// The paper's axes (spec section 2, table row `paper` or `repetitive`).
AxisPlantConfig paper_axis(int axis, bool drifting);

}  // namespace akfilc
