#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/experiment/scenario.hpp>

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

// The settings blocks shared by scenario files and the daemon's configuration (one reader each,
// so that both files read alike).
void read_filter(YamlMap& f, ParameterFilterConfig& c) {
  c.alpha = f.number("alpha", c.alpha, Range::open(0, 1));
  c.beta = f.number("beta", c.beta, Range::open(0, 1));
  c.u_gate = f.number("u_gate", c.u_gate, Range::non_negative());
  c.reps0 = f.number("reps0", c.reps0, Range::positive());
  c.reps_min = f.number("reps_min", c.reps_min, Range::positive());
  c.qth_std_init = f.number("qth_std_init", c.qth_std_init, Range::positive());
  c.qth_std_min = f.number("qth_std_min", c.qth_std_min, Range::positive());
  c.qth_std_max = f.number("qth_std_max", c.qth_std_max, Range::positive());
  if (c.qth_std_max < c.qth_std_min) f.fail("qth_std_max", "must be >= qth_std_min");
  c.p0_std = f.number("p0_std", c.p0_std, Range::positive());
  c.p0_offset_std = f.number("p0_offset_std", c.p0_offset_std, Range::positive());
  c.trial_std = f.number("trial_std", c.trial_std, Range::non_negative());
  c.trial_offset_std = f.number("trial_offset_std", c.trial_offset_std, Range::non_negative());
  f.finish();
}

void read_state_filter(YamlMap& f, StateFilterConfig& c) {
  c.alpha = f.number("alpha", c.alpha, Range::open(0, 1));
  c.beta = f.number("beta", c.beta, Range::open(0, 1));
  c.qx0 = f.number("qx0", c.qx0, Range::positive());
  c.rx0 = f.number("rx0", c.rx0, Range::positive());
  c.qx_min = f.number("qx_min", c.qx_min, Range::positive());
  c.rx_min = f.number("rx_min", c.rx_min, Range::positive());
  c.p0 = f.number("p0", c.p0, Range::positive());
  f.finish();
}

void read_predictor_settings(YamlMap& f, PredictorConfig& c) {
  c.acc_std = f.number("acc_std", c.acc_std, Range::non_negative());
  c.acc_offset_std = f.number("acc_offset_std", c.acc_offset_std, Range::non_negative());
  c.rate0_std = f.number("rate0_std", c.rate0_std, Range::positive());
  c.rate0_offset_std = f.number("rate0_offset_std", c.rate0_offset_std, Range::positive());
  c.forgetting = f.number("forgetting", c.forgetting, Range::open(0, 1));
  c.switch_on = f.number("switch_on", c.switch_on, Range::open(0, 1));
  c.switch_off = f.number("switch_off", c.switch_off, Range::positive());
  if (c.switch_off < c.switch_on) f.fail("switch_off", "must be >= switch_on");
  c.min_evidence = static_cast<int>(f.integer("min_evidence", c.min_evidence, 1, 1000));
  f.finish();
}

void read_divergence(YamlMap& f, DivergenceConfig& c) {
  c.enabled = f.boolean("enabled", c.enabled);
  c.worse_than_idle =
      f.number("worse_than_idle", c.worse_than_idle, Range{1.0, 1e308, true, false});
  c.streak = f.number("streak", c.streak, Range{1.0, 1e308, true, false});
  c.significance = f.number("significance", c.significance, Range{1.0, 1e308, true, false});
  f.finish();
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

AxisScenario read_axis(YamlMap& a, int index, int trials) {
  AxisScenario ax;
  ax.plant = paper_axis(index % 2, false);
  ax.plant.name = a.string("name", index == 0   ? "X"
                                   : index == 1 ? "Y"
                                                : "A" + std::to_string(index));
  if (auto p = a.map("plant")) {
    if (p->has("numerator") || p->has("denominator")) ax.plant.tf = read_tf(*p, "plant");
    if (!ax.plant.tf.is_stable()) {
      p->fail("denominator", "the plant is unstable (largest pole magnitude " +
                                 std::to_string(ax.plant.tf.spectral_radius()) + " >= 1)");
    }
    ax.plant.offset = p->number("offset", ax.plant.offset);
    ax.plant.x0 = p->number("x0", ax.plant.x0);
    p->finish();
  } else if (index > 1) {
    a.fail("plant", "missing (only the first two axes default to the paper's)");
  } else {
    ax.plant.x0 = index == 1 ? 0.02 : 0.0;
  }
  if (auto v = a.map("variation")) {
    auto& var = ax.plant.variation;
    var.wear = v->number("wear", 0.0, Range::half_open(0, 1));
    if (trials > 1 && 1.0 - var.wear * (trials - 1) <= 0.0) {
      v->fail("wear", "drives the gain to zero or below by trial " + std::to_string(trials - 1) +
                          " (1 - wear * i must stay > 0)");
    }
    var.pole_amplitude = v->number("pole_amplitude", 0.0, Range::half_open(0, 1));
    var.pole_period = v->number("pole_period", 0.0, Range::non_negative());
    if (var.pole_amplitude > 0.0 && var.pole_period <= 0.0) {
      v->fail("pole_period", "must be > 0 when pole_amplitude is set");
    }
    var.drift = v->number("drift", 0.0);
    if (auto rw = v->map("random_walk")) {
      var.rw_a = rw->number("a", 0.0, Range::non_negative());
      var.rw_b = rw->number("b", 0.0, Range::non_negative());
      var.rw_offset = rw->number("offset", 0.0, Range::non_negative());
      rw->finish();
    }
    v->finish();
  }
  if (auto n = a.map("noise")) {
    auto& noise = ax.plant.noise;
    noise.process_std = n->number("process_std", noise.process_std, Range::non_negative());
    noise.measurement_std =
        n->number("measurement_std", noise.measurement_std, Range::non_negative());
    noise.encoder_step = n->number("encoder_step", noise.encoder_step, Range::non_negative());
    n->finish();
  }
  int na = 1;
  int nb = 1;
  TransferFunction model_tf = ax.plant.tf;
  double model_offset = 0.0;
  YamlMap* where = &a;
  std::optional<YamlMap> m = a.map("model");
  if (m) {
    where = &*m;
    na = static_cast<int>(m->integer("na", ax.plant.tf.order(), 1, kMaxNa));
    nb = static_cast<int>(m->integer("nb", ax.plant.tf.order(), 1, kMaxNb));
    if (m->has("numerator") || m->has("denominator")) model_tf = read_tf(*m, "model");
    model_offset = m->number("offset", 0.0);
  } else {
    na = nb = ax.plant.tf.order();
    if (na > kMaxNa)
      a.fail("plant", "order above " + std::to_string(kMaxNa) + " needs a model section");
  }
  try {
    ax.nominal = ArxModel::from_transfer_function(model_tf, model_offset, na, nb);
  } catch (const std::invalid_argument& e) {
    where->fail(m ? "na" : "plant", e.what());
  }
  if (!ax.nominal.is_stable())
    where->fail(m ? "denominator" : "plant", "the nominal model is unstable");
  if (m) m->finish();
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
  if (auto l = root.map("learning")) {
    s.weights.q = l->number("q", s.weights.q, Range::positive());
    s.weights.rho = l->number("rho", s.weights.rho, Range::positive());
    s.solver = parse_solver(l->choice("solver", "riccati", {"riccati", "dense"}));
    s.error_source = l->choice("error_source", "measured", {"measured", "filtered"}) == "filtered"
                         ? ErrorSource::filtered
                         : ErrorSource::measured;
    s.min_update_fraction =
        l->number("min_update_fraction", s.min_update_fraction, Range::closed(0, 1));
    l->finish();
  }
  if (auto f = root.map("filter")) read_filter(*f, s.filter);
  if (auto f = root.map("state_filter")) read_state_filter(*f, s.state_filter);
  if (auto f = root.map("predictor")) read_predictor_settings(*f, s.predictor);
  if (auto f = root.map("divergence")) read_divergence(*f, s.divergence);

  auto axes = root.list("axes");
  if (axes.empty()) root.fail("axes", "missing (expected a list of at least one axis)");
  for (std::size_t j = 0; j < axes.size(); ++j) {
    s.axes.push_back(read_axis(axes[j], static_cast<int>(j), s.trials));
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
