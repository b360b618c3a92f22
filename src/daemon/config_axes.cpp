// The axes section: one map per axis (name, node id, scales, limits, homed position, the
// controller's model). With the simulated backend the scenario supplies each axis's plant, its
// homed position and its default nominal model.

#include <cmath>
#include <stdexcept>

#include "config_sections.hpp"
#include <akfilc/drive/can_master.hpp>

namespace akfilc::daemon::detail {

namespace {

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

// What reading one axis carries from key to key. scenario: the simulated backend's plants, or
// null for socketcan; sim: this axis's plant in it; plant_index: its index (its noise stream).
struct AxisReading {
  const WithinTrialConfig* within_trial = nullptr;  ///< learning.within_trial, read before
  const Scenario* scenario = nullptr;
  const AxisScenario* sim = nullptr;
  int plant_index = -1;
};

void read_name(YamlMap& a, AxisConfig& ax, AxisReading&) {
  ax.name = a.string("name");
  if (!is_name(ax.name, 32)) {
    a.fail("name",
           "expected 1..32 characters of A-Z a-z 0-9 _ - . (it names CSV columns and "
           "log fields), got '" +
               ax.name + "'");
  }
}

void read_node(YamlMap& a, AxisConfig& ax, AxisReading&) {
  if (!a.has("node")) a.fail("node", "missing (expected a CANopen node id 1..127)");
  ax.node = static_cast<unsigned>(a.integer("node", 0, 1, 127));
}

// csp by default on real drives (CiA 402's cyclic synchronous position: the drive's own servo
// loop takes the learned set-point); raw on the in-process drives, whose scenario plants take the
// raw input as the paper's do. Velocity and torque set-points are refused with the reason.
void read_mode(YamlMap& a, AxisConfig& ax, AxisReading& r) {
  const std::string fallback = r.scenario ? "raw" : "csp";
  if (a.has("mode") && (a.string("mode") == "csv" || a.string("mode") == "cst")) {
    a.fail("mode", "'" + a.string("mode") +
                       "' is not offered: the learned input is a position set-point (csp) or the "
                       "plant's raw input (raw); see docs/can-protocol.md, \"Modes of operation\"");
  }
  ax.mode = a.choice("mode", fallback, {"csp", "raw"}) == "csp" ? DriveMode::csp : DriveMode::raw;
}

// In csp the target position 0x607A is in the drive's position units, those of 0x6064.
void read_command_step(YamlMap& a, AxisConfig& ax, AxisReading&) {
  if (ax.mode != DriveMode::csp) {
    ax.command_step = a.number("command_step", ax.command_step, Range{0, 1e6, true, false});
    return;
  }
  ax.command_step = a.number("command_step", ax.position_step, Range{0, 1e6, true, false});
  if (ax.command_step != ax.position_step) {
    a.fail("command_step", "is " + format(ax.command_step) + "; in csp the target position " +
                               "0x607A is in the drive's position units, so it must equal " +
                               "position_step (" + format(ax.position_step) + ") or be left out");
  }
}

void hash_mode(Canonical& s, const AxisConfig& ax) {
  // Absent for raw, so that state learned before the key existed stays loadable.
  if (ax.mode != DriveMode::raw) s.text("mode", std::string(to_string(ax.mode)));
}

// The homed position: the scenario's plant's, with the simulated backend. One homed position,
// not two: the simulated drive homes its plant to the scenario's x0, so an axis x0 that
// differed would make the controller's free response d wrong.
void read_x0(YamlMap& a, AxisConfig& ax, AxisReading& r) {
  if (r.scenario) {
    r.sim = find_axis(*r.scenario, ax.name, r.plant_index);
    if (!r.sim) {
      a.fail("name", "no axis '" + ax.name + "' in the scenario '" + r.scenario->name +
                         "' (it has " + axis_names(*r.scenario) + ")");
    }
  }
  if (r.sim) {
    ax.x0 = r.sim->plant.x0;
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
}

void read_axis_model(YamlMap& a, AxisConfig& ax, AxisReading& r) {
  if (auto m = a.map("model")) {
    ax.nominal = read_model(*m);
  } else if (r.sim) {
    ax.nominal = r.sim->nominal;
  } else {
    // Real drives have no plant to take a model from, and a guessed model moves real axes.
    a.fail("model",
           "missing (expected {numerator, denominator}: the identified model of the "
           "axis is required with bus.backend socketcan)");
  }
}

void hash_model(Canonical& s, const AxisConfig& ax) {
  const ArxModel& m = ax.nominal;
  s.integer("na", m.na);
  s.integer("nb", m.nb);
  for (int j = 0; j < m.na; ++j) s.number("a", m.a[static_cast<std::size_t>(j)]);
  for (int j = 0; j < m.nb; ++j) s.number("b", m.b[static_cast<std::size_t>(j)]);
  s.number("gamma", m.gamma);
}

// In reading order. The node id counts for the learned state: it decides which motor the
// learned input drives. u_max, following_error_max and max_step are safety limits: tightening
// them must not discard what was learned (the loop clamps or stops as configured).
using AxisField = SectionField<AxisConfig, AxisReading>;
const AxisField kAxisFields[] = {
    {"name", read_name, [](Canonical& s, const AxisConfig& ax) { s.text("name", ax.name); }},
    {"node", read_node, [](Canonical& s, const AxisConfig& ax) { s.integer("node", ax.node); }},
    {"mode", read_mode, hash_mode},
    {"position_step",
     [](YamlMap& a, AxisConfig& ax, AxisReading&) {
       ax.position_step = a.number("position_step", ax.position_step, Range{0, 1, true, false});
     },
     [](Canonical& s, const AxisConfig& ax) { s.number("position_step", ax.position_step); }},
    {"command_step", read_command_step,
     [](Canonical& s, const AxisConfig& ax) { s.number("command_step", ax.command_step); }},
    {"u_max",
     [](YamlMap& a, AxisConfig& ax, AxisReading&) {
       ax.u_max = a.number("u_max", ax.u_max, Range{0, 1e9, true, false});
       check_counts(a, "u_max", ax.u_max, ax.command_step, "command_step");
     },
     nullptr},
    {"following_error_max",
     [](YamlMap& a, AxisConfig& ax, AxisReading&) {
       ax.following_error_max =
           a.number("following_error_max", ax.following_error_max, Range{0, 100, true, false});
     },
     nullptr},
    {"max_step",
     [](YamlMap& a, AxisConfig& ax, AxisReading&) {
       ax.max_step = a.number("max_step", ax.max_step, Range{0, 100, true, false});
     },
     nullptr},
    {"x0", read_x0, [](Canonical& s, const AxisConfig& ax) { s.number("x0", ax.x0); }},
    {"homing", [](YamlMap& a, AxisConfig& ax, AxisReading&) { read_axis_homing(a, ax); }, nullptr},
    {"model", read_axis_model, hash_model},
    {"identity", [](YamlMap& a, AxisConfig& ax, AxisReading&) { read_axis_commissioning(a, ax); },
     nullptr},
    {"within_trial",
     [](YamlMap& a, AxisConfig& ax, AxisReading& r) {
       ax.within_trial = *r.within_trial;  // the axis's block overrides the learning section's
       if (auto w = a.map("within_trial")) read_within_trial(*w, ax.within_trial);
     },
     [](Canonical& s, const AxisConfig& ax) {
       hash_within_trial(s, "within_trial.", ax.within_trial);
     }},
};

AxisConfig read_axis(YamlMap& a, const Scenario* scenario, const WithinTrialConfig& wt,
                     int& plant_index) {
  AxisConfig ax;
  AxisReading r;
  r.within_trial = &wt;
  r.scenario = scenario;
  for (const AxisField& f : kAxisFields) f.read(a, ax, r);
  a.finish();
  plant_index = r.plant_index;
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

}  // namespace

void read_axes(Reading& r, DaemonConfig& c) {
  const Scenario* scenario = c.bus.backend == BusBackend::simulated ? &r.scenario : nullptr;
  if (!r.root.has("axes")) {
    (void)r.root.list("axes");  // an explicit null: the defaults
    if (r.bus) {
      c.axes = default_axes(scenario, *r.bus, "scenario", r.plant_index);
    } else {
      c.axes = default_axes(scenario, r.root, "axes", r.plant_index);
    }
    for (AxisConfig& ax : c.axes) ax.within_trial = c.learning.within_trial;
    return;
  }
  r.axis_maps = r.root.list("axes");
  if (r.axis_maps.empty()) r.root.fail("axes", "expected a list of at least one axis");
  if (r.axis_maps.size() > drive::kMaxAxes) {
    // The CANopen master keeps its per-axis state in fixed-size arrays (no allocation in the
    // loop), sized for this many.
    r.root.fail("axes", "has " + std::to_string(r.axis_maps.size()) + " axes; at most " +
                            std::to_string(drive::kMaxAxes) + " are supported");
  }
  for (auto& a : r.axis_maps) {
    int index = -1;
    AxisConfig ax = read_axis(a, scenario, c.learning.within_trial, index);
    for (const auto& other : c.axes) {
      if (other.name == ax.name) a.fail("name", "axis '" + ax.name + "' is listed twice");
      if (other.node == ax.node) {
        a.fail("node",
               "node id " + std::to_string(ax.node) + " is used by axis '" + other.name + "' too");
      }
    }
    r.plant_index.push_back(index);
    c.axes.push_back(std::move(ax));
  }
}

void hash_axes(Canonical& s, const std::vector<AxisConfig>& axes) {
  s.integer("axes", static_cast<long long>(axes.size()));
  for (const AxisConfig& ax : axes) {
    for (const AxisField& f : kAxisFields) {
      if (f.hash) f.hash(s, ax);
    }
  }
}

}  // namespace akfilc::daemon::detail

namespace akfilc::daemon {
std::string_view to_string(DriveMode m) noexcept {
  return m == DriveMode::csp ? "csp" : "raw";
}
}  // namespace akfilc::daemon
