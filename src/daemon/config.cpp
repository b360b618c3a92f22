// The daemon's configuration file (docs/configuration.md describes every key).
//
// Reading order matters for the error messages and the defaults: the bus section comes first
// because, with the simulated backend, the scenario supplies each axis's plant, its homed
// position and its default nominal model; the axes come next, then the reference (whose column
// count and start values are checked against the axes), then everything else. Unknown keys are
// reported by each map's finish(), so a misspelt key never falls back to a default.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/drive/can_master.hpp>

namespace akfilc::daemon {

namespace {

// Drive objects 0x6064 (position) and 0x2000 (command) are INTEGER32 counts.
constexpr double kInt32Max = 2147483647.0;

bool is_name(const std::string& s, std::size_t max_length) {
  if (s.empty() || s.size() > max_length) return false;
  for (const char c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

std::string format(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// The learning sections (filter, state_filter, predictor_settings, divergence) are read by the
// same functions as in scenario files (experiment/scenario.hpp), so a section can be copied
// between a scenario and a daemon configuration unchanged.

void reject_keys(YamlMap& m, const std::vector<std::string>& keys, const std::string& why) {
  for (const auto& k : keys) {
    if (m.has(k)) m.fail(k, why);
    (void)m.string(k, "");
  }
}

Scenario read_scenario(YamlMap& bus) {
  const std::string name = bus.string("scenario", "paper");
  if (name == "paper" || name == "repetitive") return builtin_scenario(name);
  if (name.empty()) bus.fail("scenario", "expected paper, repetitive or a scenario file");
  std::filesystem::path p(name);
  if (p.is_relative()) p = std::filesystem::path(bus.directory()) / p;
  // load_scenario would report a missing file against the scenario's own name only; saying
  // which key named it is what the operator needs.
  if (!std::ifstream(p)) bus.fail("scenario", "cannot read the scenario file " + p.string());
  return load_scenario(p.string());
}

struct FaultMaps {
  std::optional<YamlMap> emcy;
  std::optional<YamlMap> glitch;
};

// The keys of config/drive-sim.yaml's faults section (src/drive/drive_sim.cpp).
FaultMaps read_faults(YamlMap& f, drive::DriveFaults& d) {
  FaultMaps maps;
  d.drop_fraction = f.number("drop_fraction", 0.0, Range::half_open(0, 1));
  d.delay_syncs = static_cast<int>(f.integer("delay_syncs", 0, 0, 1000));
  d.heartbeat_stop_after = f.number("heartbeat_stop_after", 0.0, Range::closed(0, 1e9));
  d.silent_after = f.number("silent_after", 0.0, Range::closed(0, 1e9));
  if ((maps.emcy = f.map("emcy"))) {
    YamlMap& e = *maps.emcy;
    d.emcy_trial = static_cast<int>(e.integer("trial", -1, -1, 1000000));
    d.emcy_sample = static_cast<int>(e.integer("sample", d.emcy_sample, 0, 10000000));
    d.emcy_node = static_cast<unsigned>(e.integer("node", 0, 0, 127));
    d.emcy_code = static_cast<std::uint16_t>(e.integer("code", d.emcy_code, 0, 0xFFFF));
    e.finish();
  }
  if ((maps.glitch = f.map("glitch"))) {
    YamlMap& g = *maps.glitch;
    d.glitch_trial = static_cast<int>(g.integer("trial", -1, -1, 1000000));
    d.glitch_sample = static_cast<int>(g.integer("sample", d.glitch_sample, 0, 10000000));
    d.glitch_node = static_cast<unsigned>(g.integer("node", 0, 0, 127));
    d.glitch_value =
        static_cast<std::int32_t>(g.integer("value", d.glitch_value, -2147483648L, 2147483647L));
    g.finish();
  }
  f.finish();
  return maps;
}

// --- axes -------------------------------------------------------------------------------------

ArxModel read_model(YamlMap& m) {
  const auto num = m.numbers("numerator", 1);
  const auto den = m.numbers("denominator", 2);
  TransferFunction tf;
  try {
    tf = TransferFunction(num, den);
  } catch (const std::invalid_argument& e) {
    m.fail("numerator", e.what());
  }
  if (tf.order() > kMaxNa) {
    m.fail("denominator", "order " + std::to_string(tf.order()) +
                              " is above the largest ARX order " + std::to_string(kMaxNa));
  }
  const int na = static_cast<int>(m.integer("na", tf.order(), 1, kMaxNa));
  const int nb = static_cast<int>(m.integer("nb", tf.order(), 1, kMaxNb));
  const double offset = m.number("offset", 0.0, Range::closed(-1e3, 1e3));
  ArxModel model;
  try {
    model = ArxModel::from_transfer_function(tf, offset, na, nb);
  } catch (const std::invalid_argument& e) {
    m.fail(na < tf.order() ? "na" : "nb", e.what());
  }
  if (!model.is_stable()) {
    // ILC on an unstable nominal model has no bounded learned input to converge to, and the
    // filter's scales assume a stable plant: refuse before anything moves.
    m.fail("denominator", "the nominal model is unstable (largest pole magnitude " +
                              format(tf.spectral_radius()) + " >= 1)");
  }
  m.finish();
  return model;
}

const AxisScenario* find_axis(const Scenario& s, const std::string& name, int& index) {
  for (std::size_t j = 0; j < s.axes.size(); ++j) {
    if (s.axes[j].plant.name == name) {
      index = static_cast<int>(j);
      return &s.axes[j];
    }
  }
  return nullptr;
}

std::string axis_names(const Scenario& s) {
  std::string out;
  for (const auto& a : s.axes) out += (out.empty() ? "" : ", ") + a.plant.name;
  return out;
}

// The counts a position or command becomes on the bus must fit INTEGER32, or the drive would
// saturate (a position at INT32 extremes is rejected as impossible by the loop).
void check_counts(YamlMap& a, const std::string& key, double value, double step,
                  const std::string& step_key) {
  if (std::abs(value) / step > kInt32Max) {
    a.fail(key, format(value) + " is " + format(std::abs(value) / step) + " counts at " + step_key +
                    " " + format(step) + ", beyond the drive's INTEGER32 range");
  }
}

// scenario: the simulated backend's plants, or null for socketcan. plant_index: the axis's
// index in the scenario (its noise stream), -1 without one.
AxisConfig read_axis(YamlMap& a, const Scenario* scenario, int& plant_index) {
  AxisConfig ax;
  ax.name = a.string("name");
  if (!is_name(ax.name, 32)) {
    a.fail("name",
           "expected 1..32 characters of A-Z a-z 0-9 _ - . (it names CSV columns and "
           "log fields), got '" +
               ax.name + "'");
  }
  if (!a.has("node")) a.fail("node", "missing (expected a CANopen node id 1..127)");
  ax.node = static_cast<unsigned>(a.integer("node", 0, 1, 127));
  ax.position_step = a.number("position_step", ax.position_step, Range{0, 1, true, false});
  ax.command_step = a.number("command_step", ax.command_step, Range{0, 1e6, true, false});
  ax.u_max = a.number("u_max", ax.u_max, Range{0, 1e9, true, false});
  check_counts(a, "u_max", ax.u_max, ax.command_step, "command_step");
  ax.following_error_max =
      a.number("following_error_max", ax.following_error_max, Range{0, 100, true, false});
  ax.max_step = a.number("max_step", ax.max_step, Range{0, 100, true, false});

  const AxisScenario* sim = nullptr;
  plant_index = -1;
  if (scenario) {
    sim = find_axis(*scenario, ax.name, plant_index);
    if (!sim) {
      a.fail("name", "no axis '" + ax.name + "' in the scenario '" + scenario->name + "' (it has " +
                         axis_names(*scenario) + ")");
    }
  }
  if (sim) {
    // One homed position, not two: the simulated drive homes its plant to the scenario's x0,
    // so an axis x0 that differed would make the controller's free response d wrong.
    ax.x0 = sim->plant.x0;
    if (a.has("x0")) {
      const double x0 = a.number("x0", Range::closed(-1e3, 1e3));
      if (x0 != ax.x0) {
        a.fail("x0", "is " + format(x0) + " but the scenario's plant homes to " + format(ax.x0) +
                         "; leave x0 unset (the scenario's is used) or make them equal");
      }
    }
  } else {
    ax.x0 = a.number("x0", ax.x0, Range::closed(-1e3, 1e3));
  }
  check_counts(a, "x0", ax.x0, ax.position_step, "position_step");

  if (auto m = a.map("model")) {
    ax.nominal = read_model(*m);
  } else if (sim) {
    ax.nominal = sim->nominal;
  } else {
    // Real drives have no plant to take a model from, and a guessed model moves real axes.
    a.fail("model",
           "missing (expected {numerator, denominator}: the identified model of the "
           "axis is required with bus.backend socketcan)");
  }
  a.finish();
  return ax;
}

// The paper's X (node 1) and Y (node 2), used when the file lists no axes.
// where.fail(key) reports a scenario without them.
std::vector<AxisConfig> default_axes(const Scenario* scenario, YamlMap& where,
                                     const std::string& key, std::vector<int>& plant_index) {
  std::vector<AxisConfig> axes;
  for (int j = 0; j < 2; ++j) {
    AxisConfig ax;
    const AxisPlantConfig paper = paper_axis(j, false);
    ax.name = paper.name;
    ax.node = static_cast<unsigned>(j + 1);
    ax.x0 = paper.x0;
    ax.nominal = ArxModel::from_transfer_function(paper.tf, 0.0, 1, 1);
    int index = -1;
    if (scenario) {
      const AxisScenario* sim = find_axis(*scenario, ax.name, index);
      if (!sim) {
        where.fail(key, "the scenario has no axis '" + ax.name + "' (it has " +
                            axis_names(*scenario) + "); list the daemon's axes under axes:");
      }
      ax.x0 = sim->plant.x0;
      ax.nominal = sim->nominal;
    }
    plant_index.push_back(index);
    axes.push_back(ax);
  }
  return axes;
}

// --- the learning hash ------------------------------------------------------------------------

// A canonical byte string: every value tagged with its name, doubles as their exact bit
// patterns (a decimal rendering could round two different values to one), strings with their
// lengths (so that no two sequences of fields serialise alike).
class Canonical {
 public:
  void number(const char* key, double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 behave identically: one learned state
    char buf[24];
    std::snprintf(buf, sizeof buf, "%016llx",
                  static_cast<unsigned long long>(std::bit_cast<std::uint64_t>(v)));
    field(key, buf);
  }
  void integer(const char* key, long long v) { field(key, std::to_string(v)); }
  void text(const char* key, const std::string& v) {
    field(key, std::to_string(v.size()) + ":" + v);
  }
  const std::string& str() const { return s_; }

 private:
  void field(const char* key, const std::string& v) {
    s_ += key;
    s_ += '=';
    s_ += v;
    s_ += ';';
  }
  std::string s_;
};

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

// The hash serialises these structs field by field; a field added to one of them must be added
// to learning_hash() too (or deliberately left out), which these checks force someone to decide.
static_assert(sizeof(ParameterFilterConfig) == 12 * sizeof(double),
              "ParameterFilterConfig changed: update learning_hash() and read_filter()");
static_assert(sizeof(StateFilterConfig) == 7 * sizeof(double),
              "StateFilterConfig changed: update learning_hash() and read_state_filter()");
static_assert(sizeof(PredictorConfig) == 8 * sizeof(double),  // 7 doubles, an int, padding
              "PredictorConfig changed: update learning_hash() and read_predictor_settings()");
static_assert(sizeof(DivergenceConfig) == 4 * sizeof(double),
              "DivergenceConfig changed: update learning_hash() and read_divergence()");
static_assert(sizeof(Weights) == 2 * sizeof(double), "Weights changed: update learning_hash()");

}  // namespace

DaemonConfig load_daemon_config(const std::string& path) {
  YamlMap root = YamlMap::load_file(path);
  DaemonConfig c;
  c.file = path;

  c.machine_id = root.string("machine_id", c.machine_id);
  if (!is_name(c.machine_id, 64)) {
    root.fail("machine_id",
              "expected 1..64 characters of A-Z a-z 0-9 _ - . (it names the "
              "machine in logs and status topics), got '" +
                  c.machine_id + "'");
  }

  // bus (first: the simulated backend's scenario supplies the axes' plants and defaults)
  std::optional<YamlMap> bus = root.map("bus");
  std::optional<YamlMap> faults_map;
  FaultMaps fault_maps;
  Scenario scenario;
  BusConfig& b = c.bus;
  if (bus) {
    b.backend = bus->choice("backend", "simulated", {"socketcan", "simulated"}) == "socketcan"
                    ? BusBackend::socketcan
                    : BusBackend::simulated;
    b.heartbeat_timeout =
        bus->number("heartbeat_timeout", b.heartbeat_timeout, Range::closed(1e-3, 60));
    b.bring_up_timeout =
        bus->number("bring_up_timeout", b.bring_up_timeout, Range{0, 600, true, false});
  }
  const bool simulated = b.backend == BusBackend::simulated;
  if (simulated) {
    if (bus) {
      reject_keys(*bus, {"interface"},
                  "is for bus.backend: socketcan; the simulated drives are in-process");
      scenario = read_scenario(*bus);
    } else {
      scenario = builtin_scenario("paper");
    }
    b.simulation.seed = scenario.seed;
    if (bus) {
      b.simulation.seed = static_cast<std::uint64_t>(
          bus->integer("seed", static_cast<long>(scenario.seed), 0, 0x7fffffffffffffffL));
      b.simulation.heartbeat_period =
          bus->number("heartbeat_period", b.simulation.heartbeat_period, Range::closed(1e-3, 60));
      if ((faults_map = bus->map("faults"))) {
        fault_maps = read_faults(*faults_map, b.simulation.faults);
      }
    }
    // (Without a bus section both are the defaults, 0.25 s against 0.1 s.)
    if (bus && !(b.heartbeat_timeout > b.simulation.heartbeat_period)) {
      bus->fail("heartbeat_timeout", "must be longer than heartbeat_period (" +
                                         format(b.simulation.heartbeat_period) +
                                         " s), or every drive is lost at once");
    }
  } else {
    b.interface = bus->string("interface", b.interface);
    // IFNAMSIZ is 16 including the terminating NUL.
    if (!is_name(b.interface, 15)) {
      bus->fail("interface",
                "expected a network interface name of 1..15 characters, got '" + b.interface + "'");
    }
    reject_keys(*bus, {"scenario", "seed", "heartbeat_period", "faults"},
                "is for bus.backend: simulated; real drives set their own heartbeat (object "
                "0x1017) and have no scenario or injected faults");
  }
  if (bus) bus->finish();

  // axes
  std::vector<YamlMap> axis_maps;
  std::vector<int> plant_index;
  const Scenario* sim_scenario = simulated ? &scenario : nullptr;
  if (root.has("axes")) {
    axis_maps = root.list("axes");
    if (axis_maps.empty()) root.fail("axes", "expected a list of at least one axis");
    if (axis_maps.size() > drive::kMaxAxes) {
      // The CANopen master keeps its per-axis state in fixed-size arrays (no allocation in the
      // loop), sized for this many.
      root.fail("axes", "has " + std::to_string(axis_maps.size()) + " axes; at most " +
                            std::to_string(drive::kMaxAxes) + " are supported");
    }
    for (auto& a : axis_maps) {
      int index = -1;
      AxisConfig ax = read_axis(a, sim_scenario, index);
      for (const auto& other : c.axes) {
        if (other.name == ax.name) a.fail("name", "axis '" + ax.name + "' is listed twice");
        if (other.node == ax.node) {
          a.fail("node", "node id " + std::to_string(ax.node) + " is used by axis '" + other.name +
                             "' too");
        }
      }
      plant_index.push_back(index);
      c.axes.push_back(std::move(ax));
    }
  } else {
    (void)root.list("axes");  // an explicit null: the defaults
    if (bus) {
      c.axes = default_axes(sim_scenario, *bus, "scenario", plant_index);
    } else {
      c.axes = default_axes(sim_scenario, root, "axes", plant_index);
    }
  }
  const int n_axes = static_cast<int>(c.axes.size());

  // trial
  std::optional<YamlMap> trial = root.map("trial");
  TrialConfig& t = c.trial;
  bool samples_given = false;
  if (trial) {
    samples_given = trial->has("samples");
    t.samples = static_cast<int>(trial->integer("samples", t.samples, 1, 10000000));
    t.period = trial->number("period", t.period, Range::closed(1e-4, 1));
    t.reference_name = trial->string("reference", t.reference_name);
    if (t.reference_name.empty())
      trial->fail("reference", "expected paper or a CSV file, got an empty string");
    t.trials = static_cast<int>(trial->integer("trials", t.trials, 0, 100000000));
    t.max_bad_fraction =
        trial->number("max_bad_fraction", t.max_bad_fraction, Range::half_open(0, 1));
    t.learning_timeout =
        trial->number("learning_timeout", t.learning_timeout, Range{0, 3600, true, false});
    t.when_done = trial->choice("when_done", "exit", {"exit", "idle"}) == "idle"
                      ? TrialConfig::WhenDone::idle
                      : TrialConfig::WhenDone::exit;
    t.autostart = trial->boolean("autostart", t.autostart);
    t.on_fault = trial->choice("on_fault", "exit", {"exit", "wait"}) == "wait"
                     ? TrialConfig::OnFault::wait
                     : TrialConfig::OnFault::exit;
    trial->finish();
  }
  if (t.reference_name == "paper") {
    if (n_axes != 2) {
      const std::string what = "the paper reference has two axes but the file has " +
                               std::to_string(n_axes) + "; give a CSV reference";
      if (trial) trial->fail("reference", what);
      root.fail("axes", what);
    }
    t.reference = paper_reference(t.samples);
  } else {
    std::filesystem::path csv(t.reference_name);
    if (csv.is_relative()) csv = std::filesystem::path(root.directory()) / csv;
    try {
      t.reference = load_reference_csv(csv.string(), n_axes);
    } catch (const ReferenceError& e) {
      // Name the configuration key as well as the CSV's own file and line.
      try {
        trial->fail("reference", e.what());
      } catch (const ConfigError& with_key) {
        throw ReferenceError(with_key.what());
      }
    }
    if (samples_given && t.reference.samples() != t.samples) {
      trial->fail("samples", "is " + std::to_string(t.samples) + " but the reference " +
                                 csv.string() +
                                 " has N = " + std::to_string(t.reference.samples()) +
                                 " (rows k = 0..N); leave samples unset or make them equal");
    }
    t.samples = t.reference.samples();
  }

  // The reference against each axis's limits: a reference the axis cannot follow would trip the
  // safety checks on every trial, so it is a configuration error, not a run-time fault.
  for (int j = 0; j < n_axes; ++j) {
    const AxisConfig& ax = c.axes[static_cast<std::size_t>(j)];
    const auto r = t.reference.table().col(j);
    auto fail_axis = [&](const std::string& key, const std::string& what) {
      if (!axis_maps.empty()) axis_maps[static_cast<std::size_t>(j)].fail(key, what);
      if (trial) trial->fail("reference", "axis " + ax.name + ": " + what);
      root.fail("trial", "axis " + ax.name + ": " + what);
    };
    if (std::abs(r(0) - ax.x0) > ax.max_step) {
      fail_axis("x0", "the axis homes to " + format(ax.x0) +
                          " but the reference starts at r(0) = " + format(r(0)) +
                          ", a jump beyond max_step " + format(ax.max_step));
    }
    for (Eigen::Index k = 0; k + 1 < r.size(); ++k) {
      if (!(std::abs(r(k + 1) - r(k)) < ax.max_step)) {
        fail_axis("max_step", format(ax.max_step) + " is below the reference's own step " +
                                  format(std::abs(r(k + 1) - r(k))) +
                                  " at k = " + std::to_string(k + 1) +
                                  "; every trial would be rejected as impossible");
      }
    }
    const double peak = r.cwiseAbs().maxCoeff() + ax.following_error_max;
    if (peak / ax.position_step > kInt32Max) {
      fail_axis("position_step", format(ax.position_step) +
                                     " m per count cannot represent the reference plus the "
                                     "following-error limit (" +
                                     format(peak) + " m) in the drive's INTEGER32 position");
    }
  }

  // learning
  LearningConfig& l = c.learning;
  if (auto m = root.map("learning")) {
    l.weights.q = m->number("q", l.weights.q, Range{0, 1e15, true, false});
    l.weights.rho = m->number("rho", l.weights.rho, Range{0, 1e15, true, false});
    l.solver = parse_solver(m->choice("solver", to_string(l.solver), {"riccati", "dense"}));
    l.predictor =
        parse_predictor(m->choice("predictor", to_string(l.predictor), {"hold", "trend", "auto"}));
    l.error_source = m->choice("error_source", "measured", {"measured", "filtered"}) == "filtered"
                         ? ErrorSource::filtered
                         : ErrorSource::measured;
    l.min_update_fraction =
        m->number("min_update_fraction", l.min_update_fraction, Range::closed(0, 1));
    if (auto f = m->map("filter")) read_filter(*f, l.filter);
    if (auto f = m->map("state_filter")) read_state_filter(*f, l.state_filter);
    if (auto f = m->map("predictor_settings")) read_predictor_settings(*f, l.predictor_config);
    if (auto f = m->map("divergence")) read_divergence(*f, l.divergence);
    m->finish();
  }

  // realtime
  if (auto m = root.map("realtime")) {
    c.realtime.priority = static_cast<int>(m->integer("priority", c.realtime.priority, 1, 99));
    // CPU_SETSIZE is 1024; whether the CPU exists is checked where the thread is pinned, since
    // a file may be validated on another machine than the one it runs on.
    c.realtime.cpu = static_cast<int>(m->integer("cpu", c.realtime.cpu, -1, 1023));
    c.realtime.lock_memory = m->boolean("lock_memory", c.realtime.lock_memory);
    m->finish();
  }

  c.state_dir = root.string("state_dir", c.state_dir);
  if (c.state_dir.empty()) root.fail("state_dir", "expected a directory, got an empty string");

  if (auto m = root.map("logging")) {
    c.logging.level =
        m->choice("level", c.logging.level, {"trace", "debug", "info", "warn", "error"});
    m->finish();
  }

  if (auto m = root.map("dds")) {
    DdsConfig& d = c.dds;
    d.enabled = m->boolean("enabled", true);
    // Cyclone's limit for a domain id is 232 (the port mapping of DDSI 2.x); 0xFFFFFFFF means
    // "the default" to Cyclone and is not a choice for a file.
    d.domain_id = static_cast<int>(m->integer("domain_id", d.domain_id, 0, 232));
    d.config_file = m->string("config", d.config_file);
    if (!d.config_file.empty()) {
      std::filesystem::path xml = d.config_file;
      if (xml.is_relative()) xml = std::filesystem::path(m->directory()) / xml;
      std::error_code ec;
      if (!std::filesystem::is_regular_file(xml, ec))
        m->fail("config", "cannot read the Cyclone DDS configuration " + xml.string());
      d.config_file = xml.lexically_normal().string();
    }
    d.traces = m->boolean("traces", d.traces);
    d.stats_period = m->number("stats_period", d.stats_period, Range::closed(0.05, 3600));
    m->finish();
  }
  // Waiting in Fault is only useful if an operator can reset it: over DDS (akf-ilc-ctl).
  if (t.on_fault == TrialConfig::OnFault::wait && !c.dds.enabled && trial) {
    trial->fail("on_fault",
                "wait needs dds.enabled: true (reset-fault comes from akf-ilc-ctl over DDS); use "
                "exit");
  }

  // The simulated drives: the scenario's plants with the daemon's node ids and scales, exactly
  // as load_drive_sim_config() builds them for the separate akf-ilc-drive-sim process.
  if (simulated) {
    drive::DriveSimConfig& s = b.simulation;
    for (std::size_t j = 0; j < c.axes.size(); ++j) {
      drive::DriveAxisConfig d;
      d.name = c.axes[j].name;
      d.node = c.axes[j].node;
      d.plant_index = plant_index[j];
      d.position_step = c.axes[j].position_step;
      d.command_step = c.axes[j].command_step;
      d.plant = scenario.axes[static_cast<std::size_t>(plant_index[j])].plant;
      s.axes.push_back(std::move(d));
    }
    // Only an armed fault (trial >= 0) is checked against the axes and N: a disabled one may keep
    // the shipped values when N is changed.
    auto check_fault = [&](std::optional<YamlMap>& m, unsigned node, int sample, int armed_trial) {
      if (!m || armed_trial < 0) return;
      bool known = node == 0;
      for (const auto& ax : c.axes) known = known || ax.node == node;
      if (!known) m->fail("node", "no axis has node id " + std::to_string(node));
      if (sample > t.samples) {
        m->fail("sample", std::to_string(sample) + " is beyond the trial's N = " +
                              std::to_string(t.samples) + "; the fault would never fire");
      }
    };
    check_fault(fault_maps.emcy, s.faults.emcy_node, s.faults.emcy_sample, s.faults.emcy_trial);
    check_fault(fault_maps.glitch, s.faults.glitch_node, s.faults.glitch_sample,
                s.faults.glitch_trial);
    // A planned run beyond the simulated tool's life would end in a divergence fault: refused
    // here, as akf-ilc-sim refuses it. (Until stopped, trials: 0, it is the operator's call.)
    const GainLifetime life = simulated_gain_lifetime(c);
    if (t.trials > 0 && life.trial >= 0 && t.trials > life.trial) {
      const std::string what = std::to_string(t.trials) + " trials, but the simulated axis " +
                               life.axis + "'s gain wears to zero at trial " +
                               std::to_string(life.trial) + " (bus.scenario " + scenario.name +
                               "); plan at most " + std::to_string(life.trial) +
                               " or use a scenario without wear";
      if (trial) trial->fail("trials", what);
      root.fail("trial", what);
    }
  }

  root.finish();
  return c;
}

GainLifetime simulated_gain_lifetime(const DaemonConfig& config) {
  GainLifetime out;
  if (config.bus.backend != BusBackend::simulated) return out;
  for (const auto& d : config.bus.simulation.axes) {
    const double wear = d.plant.variation.wear;
    if (!(wear > 0.0)) continue;
    // The first i with 1 - wear i <= 0 (the check of akf-ilc-sim), rounding aside.
    auto i = static_cast<int>(std::min(std::ceil(1.0 / wear), 1e9));
    while (i > 0 && 1.0 - wear * (i - 1) <= 0.0) --i;
    while (1.0 - wear * i > 0.0) ++i;
    if (out.trial < 0 || i < out.trial) out = {i, d.name};
  }
  return out;
}

std::uint64_t learning_hash(const DaemonConfig& config) {
  Canonical s;
  // Bump the version when the serialisation changes, so that an old state file is refused
  // rather than matched by accident.
  s.text("format", "akf-ilc learning hash 1");
  s.integer("axes", static_cast<long long>(config.axes.size()));
  for (const auto& ax : config.axes) {
    s.text("name", ax.name);
    // The node id decides which motor the learned input drives: a re-addressed drive must not
    // receive another axis's input.
    s.integer("node", ax.node);
    s.number("position_step", ax.position_step);
    s.number("command_step", ax.command_step);
    s.number("x0", ax.x0);
    const ArxModel& m = ax.nominal;
    s.integer("na", m.na);
    s.integer("nb", m.nb);
    for (int j = 0; j < m.na; ++j) s.number("a", m.a[static_cast<std::size_t>(j)]);
    for (int j = 0; j < m.nb; ++j) s.number("b", m.b[static_cast<std::size_t>(j)]);
    s.number("gamma", m.gamma);
    // u_max, following_error_max and max_step are safety limits: tightening them must not
    // discard what was learned (the loop clamps or stops as configured).
  }
  const TrialConfig& t = config.trial;
  s.integer("samples", t.samples);
  s.number("period", t.period);
  // The samples, not the file name: moving the CSV keeps the state, editing it does not.
  const Eigen::MatrixXd& r = t.reference.table();
  s.integer("reference_rows", r.rows());
  s.integer("reference_cols", r.cols());
  for (Eigen::Index k = 0; k < r.rows(); ++k) {
    for (Eigen::Index j = 0; j < r.cols(); ++j) s.number("r", r(k, j));
  }
  const LearningConfig& l = config.learning;
  s.number("q", l.weights.q);
  s.number("rho", l.weights.rho);
  s.text("solver", to_string(l.solver));
  s.text("predictor", to_string(l.predictor));
  s.text("error_source", l.error_source == ErrorSource::filtered ? "filtered" : "measured");
  s.number("min_update_fraction", l.min_update_fraction);
  const ParameterFilterConfig& f = l.filter;
  s.number("filter.alpha", f.alpha);
  s.number("filter.beta", f.beta);
  s.number("filter.u_gate", f.u_gate);
  s.number("filter.reps0", f.reps0);
  s.number("filter.reps_min", f.reps_min);
  s.number("filter.qth_std_init", f.qth_std_init);
  s.number("filter.qth_std_min", f.qth_std_min);
  s.number("filter.qth_std_max", f.qth_std_max);
  s.number("filter.p0_std", f.p0_std);
  s.number("filter.p0_offset_std", f.p0_offset_std);
  s.number("filter.trial_std", f.trial_std);
  s.number("filter.trial_offset_std", f.trial_offset_std);
  const StateFilterConfig& sf = l.state_filter;
  s.number("state_filter.alpha", sf.alpha);
  s.number("state_filter.beta", sf.beta);
  s.number("state_filter.qx0", sf.qx0);
  s.number("state_filter.rx0", sf.rx0);
  s.number("state_filter.qx_min", sf.qx_min);
  s.number("state_filter.rx_min", sf.rx_min);
  s.number("state_filter.p0", sf.p0);
  const PredictorConfig& p = l.predictor_config;
  s.number("predictor.acc_std", p.acc_std);
  s.number("predictor.acc_offset_std", p.acc_offset_std);
  s.number("predictor.rate0_std", p.rate0_std);
  s.number("predictor.rate0_offset_std", p.rate0_offset_std);
  s.number("predictor.forgetting", p.forgetting);
  s.number("predictor.switch_on", p.switch_on);
  s.number("predictor.switch_off", p.switch_off);
  s.integer("predictor.min_evidence", p.min_evidence);
  const DivergenceConfig& d = l.divergence;
  s.integer("divergence.enabled", d.enabled ? 1 : 0);
  s.number("divergence.worse_than_idle", d.worse_than_idle);
  s.number("divergence.streak", d.streak);
  s.number("divergence.significance", d.significance);
  return fnv1a64(s.str());
}

}  // namespace akfilc::daemon
