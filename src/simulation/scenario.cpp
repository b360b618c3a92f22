#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace akfilc {

Scenario builtin_scenario(const std::string& name) {
  if (name != "paper" && name != "repetitive") {
    throw std::invalid_argument("unknown built-in scenario '" + name + "'");
  }
  Scenario s;
  s.name = name;
  s.reference = paper_reference(s.samples);
  const PidGains pid[2] = {{150.0, 300.0, 0.0}, {120.0, 200.0, 0.0}};
  for (int j = 0; j < 2; ++j) {
    AxisScenario a;
    a.plant = paper_axis(j, name == "paper");
    a.nominal = ArxModel::from_transfer_function(a.plant.tf, 0.0, 1, 1);
    a.pid = pid[j];
    s.axes.push_back(a);
  }
  return s;
}

namespace {

// The stability check finds the poles as the eigenvalues of an order x order companion matrix
// (O(order^3) time, order^2 memory): without a bound, a 5 kB file of zeros kept the loader busy
// for minutes, and a larger one asked for gigabytes. A plant of a machine axis has a handful of
// poles; the controller's model at most kMaxNa.
constexpr std::size_t kMaxPlantOrder = 20;

TransferFunction read_tf(YamlMap& m, const std::string& what) {
  const auto num = m.numbers("numerator", 1);
  const auto den = m.numbers("denominator", 2);
  if (den.size() - 1 > kMaxPlantOrder) {
    m.fail("denominator", what + ": order " + std::to_string(den.size() - 1) +
                              " is above the largest supported order " +
                              std::to_string(kMaxPlantOrder));
  }
  try {
    return TransferFunction(num, den);
  } catch (const std::invalid_argument& e) {
    m.fail("numerator", what + ": " + e.what());
  }
}

// The plant section; the first two axes default to the paper's X and Y.
void read_plant(YamlMap& a, int index, AxisPlantConfig& plant) {
  if (auto p = a.map("plant")) {
    if (p->has("numerator") || p->has("denominator")) plant.tf = read_tf(*p, "plant");
    if (!plant.tf.is_stable()) {
      p->fail("denominator", "the plant is unstable (largest pole magnitude " +
                                 std::to_string(plant.tf.spectral_radius()) + " >= 1)");
    }
    plant.offset = p->number("offset", plant.offset);
    plant.x0 = p->number("x0", plant.x0);
    plant.actuator_lag = p->number("actuator_lag", 0.0, Range::half_open(0, 1));
    plant.delay = static_cast<int>(p->integer("delay", 0, 0, 100));
    p->finish();
  } else if (index > 1) {
    a.fail("plant", "missing (only the first two axes default to the paper's)");
  } else {
    plant.x0 = index == 1 ? 0.02 : 0.0;
  }
}

// The trial-to-trial variation of spec section 2 (wear, pole oscillation, drift, random walk).
void read_variation(YamlMap& v, int trials, PlantVariation& var) {
  var.wear = v.number("wear", 0.0, Range::half_open(0, 1));
  if (trials > 1 && 1.0 - var.wear * (trials - 1) <= 0.0) {
    v.fail("wear", "drives the gain to zero or below by trial " + std::to_string(trials - 1) +
                       " (1 - wear * i must stay > 0)");
  }
  var.pole_amplitude = v.number("pole_amplitude", 0.0, Range::half_open(0, 1));
  var.pole_period = v.number("pole_period", 0.0, Range::non_negative());
  if (var.pole_amplitude > 0.0 && var.pole_period <= 0.0) {
    v.fail("pole_period", "must be > 0 when pole_amplitude is set");
  }
  var.drift = v.number("drift", 0.0);
  if (auto rw = v.map("random_walk")) {
    var.rw_a = rw->number("a", 0.0, Range::non_negative());
    var.rw_b = rw->number("b", 0.0, Range::non_negative());
    var.rw_offset = rw->number("offset", 0.0, Range::non_negative());
    rw->finish();
  }
  v.finish();
}

// The controller's nominal model: the model section, or the plant's own transfer function.
ArxModel read_nominal(YamlMap& a, const AxisPlantConfig& plant) {
  int na = 1;
  int nb = 1;
  TransferFunction model_tf = plant.tf;
  double model_offset = 0.0;
  YamlMap* where = &a;
  std::optional<YamlMap> m = a.map("model");
  if (m) {
    where = &*m;
    na = static_cast<int>(m->integer("na", plant.tf.order(), 1, kMaxNa));
    nb = static_cast<int>(m->integer("nb", plant.tf.order(), 1, kMaxNb));
    if (m->has("numerator") || m->has("denominator")) model_tf = read_tf(*m, "model");
    model_offset = m->number("offset", 0.0);
  } else {
    na = nb = plant.tf.order();
    if (na > kMaxNa)
      a.fail("plant", "order above " + std::to_string(kMaxNa) + " needs a model section");
  }
  ArxModel nominal;
  try {
    nominal = ArxModel::from_transfer_function(model_tf, model_offset, na, nb);
  } catch (const std::invalid_argument& e) {
    where->fail(m ? "na" : "plant", e.what());
  }
  if (!nominal.is_stable())
    where->fail(m ? "denominator" : "plant", "the nominal model is unstable");
  if (m) m->finish();
  return nominal;
}

AxisScenario read_axis(YamlMap& a, int index, int trials, const WithinTrialConfig& wt) {
  AxisScenario ax;
  ax.within_trial = wt;
  if (auto w = a.map("within_trial")) read_within_trial(*w, ax.within_trial);
  ax.plant = paper_axis(index % 2, false);
  ax.plant.name = a.string("name", index == 0   ? "X"
                                   : index == 1 ? "Y"
                                                : "A" + std::to_string(index));
  read_plant(a, index, ax.plant);
  if (auto v = a.map("variation")) read_variation(*v, trials, ax.plant.variation);
  if (auto n = a.map("noise")) {
    auto& noise = ax.plant.noise;
    noise.process_std = n->number("process_std", noise.process_std, Range::non_negative());
    noise.measurement_std =
        n->number("measurement_std", noise.measurement_std, Range::non_negative());
    noise.encoder_step = n->number("encoder_step", noise.encoder_step, Range::non_negative());
    n->finish();
  }
  ax.nominal = read_nominal(a, ax.plant);
  if (auto pid = a.map("pid")) {
    ax.pid.kp = pid->number("kp", 0.0);
    ax.pid.ki = pid->number("ki", 0.0);
    ax.pid.kd = pid->number("kd", 0.0);
    pid->finish();
  } else {
    ax.pid = index == 1 ? PidGains{120.0, 200.0, 0.0} : PidGains{150.0, 300.0, 0.0};
  }
  a.finish();
  return ax;
}

}  // namespace

Scenario load_scenario(const std::string& path) {
  YamlMap root = YamlMap::load_file(path);
  Scenario s;
  s.file = path;
  s.name = root.string("name", std::filesystem::path(path).stem().string());
  s.trials = static_cast<int>(root.integer("trials", s.trials, 1, 100000));
  s.seed = static_cast<std::uint64_t>(root.integer("seed", 1, 0, 0x7fffffffffffffffL));

  bool samples_given = false;
  if (auto t = root.map("trial")) {
    samples_given = t->has("samples");
    s.samples = static_cast<int>(t->integer("samples", s.samples, 1, 10000000));
    s.period = t->number("period", s.period, Range::positive());
    s.reference_name = t->string("reference", "paper");
    t->finish();
  }
  auto learning = root.map("learning");
  if (auto& l = learning) {
    read_weights(*l, s.weights, s.period);
    s.solver = parse_solver(l->choice("solver", "riccati", {"riccati", "dense"}));
    s.error_source = l->choice("error_source", "measured", {"measured", "filtered"}) == "filtered"
                         ? ErrorSource::filtered
                         : ErrorSource::measured;
    s.min_update_fraction =
        l->number("min_update_fraction", s.min_update_fraction, Range::closed(0, 1));
    if (auto w = l->map("within_trial")) read_within_trial(*w, s.within_trial);
    l->finish();
  }
  if (auto f = root.map("filter")) read_filter(*f, s.filter);
  if (auto f = root.map("state_filter")) read_state_filter(*f, s.state_filter);
  if (auto f = root.map("predictor")) read_predictor_settings(*f, s.predictor);
  if (auto f = root.map("divergence")) read_divergence(*f, s.divergence);

  auto axes = root.list("axes");
  if (axes.empty()) root.fail("axes", "missing (expected a list of at least one axis)");
  for (std::size_t j = 0; j < axes.size(); ++j) {
    s.axes.push_back(read_axis(axes[j], static_cast<int>(j), s.trials, s.within_trial));
  }
  for (const auto& a : s.axes) {
    if (learning) check_bandwidth_rho(*learning, s.weights, s.period, a.nominal, a.plant.name);
  }
  for (std::size_t j = 0; j < s.axes.size(); ++j) {
    for (std::size_t l = 0; l < j; ++l) {
      if (s.axes[j].plant.name == s.axes[l].plant.name) {
        axes[j].fail("name", "duplicate axis name '" + s.axes[j].plant.name + "'");
      }
    }
  }

  if (s.reference_name == "paper") {
    if (s.axes.size() != 2)
      root.fail("axes", "the paper reference has two axes; give a CSV reference for others");
    s.reference = paper_reference(s.samples);
  } else {
    std::filesystem::path csv(s.reference_name);
    if (csv.is_relative()) csv = std::filesystem::path(root.directory()) / csv;
    s.reference = load_reference_csv(csv.string(), static_cast<int>(s.axes.size()));
    if (samples_given && s.reference.samples() != s.samples) {
      throw ConfigError(path, 0, "trial.samples",
                        "is " + std::to_string(s.samples) + " but the reference " + csv.string() +
                            " has N = " + std::to_string(s.reference.samples()));
    }
    s.samples = s.reference.samples();
  }
  root.finish();
  return s;
}

}  // namespace akfilc
