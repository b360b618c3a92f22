// config/drive-sim.yaml: akf-ilc-drive-sim's configuration file, and the parts of it that the
// daemon's simulated bus shares (identity, SDO faults).

#include <cmath>
#include <filesystem>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/simulation/drive_sim.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace akfilc::drive {

DriveIdentity read_identity(YamlMap& m) {
  DriveIdentity id;
  id.vendor_id = static_cast<std::uint32_t>(m.integer("vendor_id", id.vendor_id, 0, 0xFFFFFFFFL));
  id.product_code =
      static_cast<std::uint32_t>(m.integer("product_code", id.product_code, 0, 0xFFFFFFFFL));
  id.revision = static_cast<std::uint32_t>(m.integer("revision", id.revision, 0, 0xFFFFFFFFL));
  id.serial_base =
      static_cast<std::uint32_t>(m.integer("serial_base", id.serial_base, 0, 0xFFFFFF00L));
  m.finish();
  return id;
}

std::vector<DriveFaults::Sdo> read_sdo_faults(YamlMap& faults) {
  std::vector<DriveFaults::Sdo> out;
  for (YamlMap& m : faults.list("sdo")) {
    DriveFaults::Sdo f;
    const std::string kind = m.choice("kind", "no_answer", {"no_answer", "abort", "wrong_value"});
    f.kind = kind == "abort"         ? DriveFaults::Sdo::Kind::abort
             : kind == "wrong_value" ? DriveFaults::Sdo::Kind::wrong_value
                                     : DriveFaults::Sdo::Kind::no_answer;
    f.node = static_cast<unsigned>(m.integer("node", 0, 0, 127));
    if (!m.has("index")) m.fail("index", "missing (expected the object's index, e.g. 0x1017)");
    f.index = static_cast<std::uint16_t>(m.integer("index", 0, 0, 0xFFFF));
    f.subindex = static_cast<std::uint8_t>(m.integer("subindex", 0, 0, 0xFF));
    const long dflt = f.kind == DriveFaults::Sdo::Kind::abort ? 0x08000000L : 0L;
    f.value = static_cast<std::uint32_t>(m.integer("value", dflt, 0, 0xFFFFFFFFL));
    m.finish();
    out.push_back(f);
  }
  return out;
}

DriveFaults::Homing read_homing_fault(YamlMap& faults) {
  DriveFaults::Homing h;
  if (auto m = faults.map("homing")) {
    const std::string kind = m->choice("kind", "error", {"error", "stall"});
    h.kind = kind == "stall" ? DriveFaults::Homing::Kind::stall : DriveFaults::Homing::Kind::error;
    h.node = static_cast<unsigned>(m->integer("node", 0, 0, 127));
    h.trial = static_cast<int>(m->integer("trial", -1, -1, 1000000));
    m->finish();
  }
  return h;
}

namespace {

// One axis of the file: its scenario plant, node id, scales and software limits.
DriveAxisConfig read_drive_axis(YamlMap& a, const Scenario& scenario, const DriveSimConfig& c) {
  DriveAxisConfig ax;
  ax.name = a.string("name");
  bool found = false;
  for (std::size_t j = 0; j < scenario.axes.size(); ++j) {
    if (scenario.axes[j].plant.name == ax.name) {
      ax.plant = scenario.axes[j].plant;
      ax.plant_index = static_cast<int>(j);
      found = true;
    }
  }
  if (!found) a.fail("name", "no axis '" + ax.name + "' in the scenario");
  ax.node = static_cast<unsigned>(a.integer("node", 0, 1, 127));
  if (ax.node == 0) a.fail("node", "missing (expected a CANopen node id 1..127)");
  ax.position_step = a.number("position_step", ax.position_step, Range::positive());
  ax.command_step = a.number("command_step", ax.command_step, Range::positive());
  if (a.has("software_limits")) {
    const std::vector<double> lim = a.numbers("software_limits", 2, Range{-1e3, 1e3});
    if (lim.size() != 2 || !(lim[0] < lim[1]))
      a.fail("software_limits", "expected [min, max] in metres, min below max");
    for (std::size_t k = 0; k < 2; ++k)
      ax.software_limits[k] = static_cast<std::int32_t>(std::round(lim[k] / ax.position_step));
  }
  for (const auto& other : c.axes) {
    if (other.node == ax.node)
      a.fail("node", "node id " + std::to_string(ax.node) + " is used twice");
    if (other.name == ax.name) a.fail("name", "axis '" + ax.name + "' is listed twice");
  }
  a.finish();
  return ax;
}

}  // namespace

DriveSimFile load_drive_sim_config(const std::string& path) {
  YamlMap root = YamlMap::load_file(path);
  DriveSimFile out;
  out.interface = root.string("interface", out.interface);
  std::string scenario_path = root.string("scenario", "");
  Scenario scenario;
  if (scenario_path.empty() || scenario_path == "paper" || scenario_path == "repetitive") {
    scenario = builtin_scenario(scenario_path.empty() ? "paper" : scenario_path);
  } else {
    std::filesystem::path p(scenario_path);
    if (p.is_relative()) p = std::filesystem::path(root.directory()) / p;
    scenario = load_scenario(p.string());
  }
  DriveSimConfig& c = out.config;
  c.seed = static_cast<std::uint64_t>(
      root.integer("seed", static_cast<long>(scenario.seed), 0, 0x7fffffffffffffffL));
  c.heartbeat_period =
      root.number("heartbeat_period", c.heartbeat_period, Range{1e-3, 60.0, false, false});
  c.first_trial = static_cast<int>(root.integer("first_trial", 0, 0, 1000000));
  auto axes = root.list("axes");
  if (axes.empty()) root.fail("axes", "missing (expected a list of axes with name and node)");
  for (auto& a : axes) c.axes.push_back(read_drive_axis(a, scenario, c));
  if (auto f = root.map("faults")) {
    DriveFaults& d = c.faults;
    d.drop_fraction = f->number("drop_fraction", 0.0, Range::half_open(0, 1));
    d.delay_syncs = static_cast<int>(f->integer("delay_syncs", 0, 0, 1000));
    d.heartbeat_stop_after = f->number("heartbeat_stop_after", 0.0, Range::non_negative());
    if (auto h = f->map("heartbeat_stop")) {
      d.heartbeat_stop_trial = static_cast<int>(h->integer("trial", -1, -1, 1000000));
      d.heartbeat_stop_sample = static_cast<int>(h->integer("sample", 0, 0, 10000000));
      h->finish();
    }
    d.silent_after = f->number("silent_after", 0.0, Range::non_negative());
    if (auto e = f->map("emcy")) {
      d.emcy_trial = static_cast<int>(e->integer("trial", -1, -1, 1000000));
      d.emcy_sample = static_cast<int>(e->integer("sample", d.emcy_sample, 0, 10000000));
      d.emcy_node = static_cast<unsigned>(e->integer("node", 0, 0, 127));
      d.emcy_code = static_cast<std::uint16_t>(e->integer("code", d.emcy_code, 0, 0xFFFF));
      e->finish();
    }
    if (auto g = f->map("glitch")) {
      d.glitch_trial = static_cast<int>(g->integer("trial", -1, -1, 1000000));
      d.glitch_sample = static_cast<int>(g->integer("sample", d.glitch_sample, 0, 10000000));
      d.glitch_node = static_cast<unsigned>(g->integer("node", 0, 0, 127));
      d.glitch_value =
          static_cast<std::int32_t>(g->integer("value", d.glitch_value, -2147483648L, 2147483647L));
      g->finish();
    }
    d.sdo = read_sdo_faults(*f);
    d.homing = read_homing_fault(*f);
    f->finish();
  }
  if (auto id = root.map("identity")) c.identity = read_identity(*id);
  root.finish();
  return out;
}

}  // namespace akfilc::drive
