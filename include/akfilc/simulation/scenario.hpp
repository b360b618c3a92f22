#pragma once
// A scenario of the offline experiment: the plant of every axis (spec section 2), the
// controller's nominal model and orders, the weights, the filter and predictor settings, the
// number of trials and the seed. Loaded from YAML (config/scenarios/*.yaml) with strict
// validation: unknown keys, wrong types and out-of-range values are ConfigErrors that name the
// file, line and key.

#include <cstdint>
#include <string>
#include <vector>

#include <akfilc/config/settings_blocks.hpp>
#include <akfilc/estimation/parameter_filter.hpp>
#include <akfilc/estimation/predictor.hpp>
#include <akfilc/estimation/state_filter.hpp>
#include <akfilc/learning/diagnostics.hpp>
#include <akfilc/learning/error_source.hpp>
#include <akfilc/learning/pid.hpp>
#include <akfilc/learning/solver.hpp>
#include <akfilc/learning/trial_learning.hpp>
#include <akfilc/lifted/arx_model.hpp>
#include <akfilc/plant/plant.hpp>
#include <akfilc/reference/reference.hpp>

namespace akfilc {

struct AxisScenario {
  AxisPlantConfig plant;
  ArxModel nominal;  ///< the controller's model (defaults to the plant's nominal)
  PidGains pid;
  WithinTrialConfig within_trial;  ///< learning.within_trial, or the axis's own
};

struct Scenario {
  std::string name = "paper";
  std::string file;  ///< where it was loaded from, if anywhere
  int samples = 200;
  double period = 0.01;
  std::string reference_name = "paper";  ///< "paper" or the CSV path
  Reference reference;
  int trials = 50;
  std::uint64_t seed = 1;
  std::vector<AxisScenario> axes;
  Weights weights;
  SolverKind solver = SolverKind::riccati;
  ErrorSource error_source = ErrorSource::measured;
  ParameterFilterConfig filter;
  StateFilterConfig state_filter;
  PredictorConfig predictor;
  DivergenceConfig divergence;
  WithinTrialConfig within_trial;  ///< learning.within_trial (each axis may override it)
  /// An estimate is used only from trials where the filter updated on this fraction of samples.
  double min_update_fraction = 0.25;

  /// First trial of the steady-state window: trials [steady_from, trials) (30..49 of 50).
  int steady_from() const { return trials - (2 * trials) / 5; }
};

/// The built-in scenarios: "paper" (drifting) and "repetitive" (spec section 2's table).
Scenario builtin_scenario(const std::string& name);

/// Loads and validates a scenario file. Throws ConfigError (and ReferenceError for a bad CSV).
Scenario load_scenario(const std::string& path);

}  // namespace akfilc
