// The bus section and, with the simulated backend, its drives: the scenario whose plants they
// run, the seed, the heartbeat and the injected faults (the keys of config/drive-sim.yaml).

#include <filesystem>
#include <fstream>

#include "config_sections.hpp"
#include <akfilc/simulation/drive_sim.hpp>

namespace akfilc::daemon::detail {

namespace {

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

// The keys of config/drive-sim.yaml's faults section (src/simulation/drive_sim.cpp).
void read_faults(YamlMap& f, drive::DriveFaults& d, Reading& r) {
  d.drop_fraction = f.number("drop_fraction", 0.0, Range::half_open(0, 1));
  d.delay_syncs = static_cast<int>(f.integer("delay_syncs", 0, 0, 1000));
  d.heartbeat_stop_after = f.number("heartbeat_stop_after", 0.0, Range::closed(0, 1e9));
  if (auto h = f.map("heartbeat_stop")) {
    d.heartbeat_stop_trial = static_cast<int>(h->integer("trial", -1, -1, 1000000));
    d.heartbeat_stop_sample = static_cast<int>(h->integer("sample", 0, 0, 10000000));
    h->finish();
  }
  d.silent_after = f.number("silent_after", 0.0, Range::closed(0, 1e9));
  if ((r.emcy = f.map("emcy"))) {
    YamlMap& e = *r.emcy;
    d.emcy_trial = static_cast<int>(e.integer("trial", -1, -1, 1000000));
    d.emcy_sample = static_cast<int>(e.integer("sample", d.emcy_sample, 0, 10000000));
    d.emcy_node = static_cast<unsigned>(e.integer("node", 0, 0, 127));
    d.emcy_code = static_cast<std::uint16_t>(e.integer("code", d.emcy_code, 0, 0xFFFF));
    e.finish();
  }
  if ((r.glitch = f.map("glitch"))) {
    YamlMap& g = *r.glitch;
    d.glitch_trial = static_cast<int>(g.integer("trial", -1, -1, 1000000));
    d.glitch_sample = static_cast<int>(g.integer("sample", d.glitch_sample, 0, 10000000));
    d.glitch_node = static_cast<unsigned>(g.integer("node", 0, 0, 127));
    d.glitch_value =
        static_cast<std::int32_t>(g.integer("value", d.glitch_value, -2147483648L, 2147483647L));
    g.finish();
  }
  d.sdo = drive::read_sdo_faults(f);
  d.homing = drive::read_homing_fault(f);
  f.finish();
}

// The simulated backend's keys of the bus section (none without one: the paper scenario).
void read_simulation(Reading& r, BusConfig& b) {
  std::optional<YamlMap>& bus = r.bus;
  if (bus) {
    reject_keys(*bus, {"interface"},
                "is for bus.backend: socketcan; the simulated drives are in-process");
    r.scenario = read_scenario(*bus);
  } else {
    r.scenario = builtin_scenario("paper");
  }
  b.simulation.seed = r.scenario.seed;
  if (!bus) return;  // heartbeat_timeout and heartbeat_period are the defaults, 0.25 s > 0.1 s
  b.simulation.seed = static_cast<std::uint64_t>(
      bus->integer("seed", static_cast<long>(r.scenario.seed), 0, 0x7fffffffffffffffL));
  if (auto faults = bus->map("faults")) read_faults(*faults, b.simulation.faults, r);
  if (auto id = bus->map("identity")) b.simulation.identity = drive::read_identity(*id);
}

void read_socketcan(YamlMap& bus, BusConfig& b) {
  b.interface = bus.string("interface", b.interface);
  // IFNAMSIZ is 16 including the terminating NUL.
  if (!is_name(b.interface, 15)) {
    bus.fail("interface",
             "expected a network interface name of 1..15 characters, got '" + b.interface + "'");
  }
  reject_keys(bus, {"scenario", "seed", "faults", "identity"},
              "is for bus.backend: simulated; real drives have no scenario or injected faults");
}

// Only an armed fault (trial >= 0) is checked against the axes and N: a disabled one may keep
// the shipped values when N is changed.
void check_fault(const DaemonConfig& c, std::optional<YamlMap>& m, unsigned node, int sample,
                 int armed_trial) {
  if (!m || armed_trial < 0) return;
  bool known = node == 0;
  for (const auto& ax : c.axes) known = known || ax.node == node;
  if (!known) m->fail("node", "no axis has node id " + std::to_string(node));
  if (sample > c.trial.samples) {
    m->fail("sample", std::to_string(sample) + " is beyond the trial's N = " +
                          std::to_string(c.trial.samples) + "; the fault would never fire");
  }
}

}  // namespace

void read_bus(Reading& r, DaemonConfig& c) {
  BusConfig& b = c.bus;
  r.bus = r.root.map("bus");
  if (r.bus) {
    b.backend = r.bus->choice("backend", "simulated", {"socketcan", "simulated"}) == "socketcan"
                    ? BusBackend::socketcan
                    : BusBackend::simulated;
    b.heartbeat_timeout =
        r.bus->number("heartbeat_timeout", b.heartbeat_timeout, Range::closed(1e-3, 60));
    b.bring_up_timeout =
        r.bus->number("bring_up_timeout", b.bring_up_timeout, Range{0, 600, true, false});
    // What akf-ilcd writes to every drive's 0x1017 (UNSIGNED16 ms) at bring-up.
    b.heartbeat_period =
        r.bus->number("heartbeat_period", b.heartbeat_period, Range::closed(1e-3, 60));
    b.sdo_timeout = r.bus->number("sdo_timeout", b.sdo_timeout, Range::closed(1e-3, 10));
    b.sdo_retries = static_cast<int>(r.bus->integer("sdo_retries", b.sdo_retries, 0, 10));
    if (!(b.heartbeat_timeout > b.heartbeat_period)) {
      r.bus->fail("heartbeat_timeout", "must be longer than heartbeat_period (" +
                                           format(b.heartbeat_period) +
                                           " s), or every drive is lost at once");
    }
  }
  b.simulation.heartbeat_period = b.heartbeat_period;
  if (b.backend == BusBackend::simulated) {
    read_simulation(r, b);
  } else {
    read_socketcan(*r.bus, b);  // socketcan is only ever chosen in a bus section
  }
  if (r.bus) r.bus->finish();
}

// The simulated drives: the scenario's plants with the daemon's node ids and scales, exactly
// as load_drive_sim_config() builds them for the separate akf-ilc-drive-sim process.
void build_simulation(Reading& r, DaemonConfig& c) {
  if (c.bus.backend != BusBackend::simulated) return;
  drive::DriveSimConfig& s = c.bus.simulation;
  for (std::size_t j = 0; j < c.axes.size(); ++j) {
    drive::DriveAxisConfig d;
    d.name = c.axes[j].name;
    d.node = c.axes[j].node;
    d.plant_index = r.plant_index[j];
    d.position_step = c.axes[j].position_step;
    d.command_step = c.axes[j].command_step;
    d.plant = r.scenario.axes[static_cast<std::size_t>(r.plant_index[j])].plant;
    s.axes.push_back(std::move(d));
  }
  check_fault(c, r.emcy, s.faults.emcy_node, s.faults.emcy_sample, s.faults.emcy_trial);
  check_fault(c, r.glitch, s.faults.glitch_node, s.faults.glitch_sample, s.faults.glitch_trial);
  // A planned run beyond the simulated tool's life would end in a divergence fault: refused
  // here, as akf-ilc-sim refuses it. (Until stopped, trials: 0, it is the operator's call.)
  const GainLifetime life = drive::gain_lifetime(s);
  const int trials = c.trial.trials;
  if (trials > 0 && life.trial >= 0 && trials > life.trial) {
    const std::string what = std::to_string(trials) + " trials, but the simulated axis " +
                             life.axis + "'s gain wears to zero at trial " +
                             std::to_string(life.trial) + " (bus.scenario " + r.scenario.name +
                             "); plan at most " + std::to_string(life.trial) +
                             " or use a scenario without wear";
    if (r.trial) r.trial->fail("trials", what);
    r.root.fail("trial", what);
  }
}

}  // namespace akfilc::daemon::detail

namespace akfilc::daemon {

GainLifetime simulated_gain_lifetime(const DaemonConfig& config) {
  if (config.bus.backend != BusBackend::simulated) return {};
  return drive::gain_lifetime(config.bus.simulation);
}

}  // namespace akfilc::daemon
