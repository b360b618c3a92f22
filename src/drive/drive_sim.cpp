#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <poll.h>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/drive/drive_sim.hpp>
#include <akfilc/experiment/scenario.hpp>

namespace akfilc::drive {

namespace co = can::canopen;
namespace ds = can::cia402;

DriveSimulator::DriveSimulator(DriveSimConfig config)
    : cfg_(std::move(config)), drop_rng_(mix_seed(cfg_.seed, 0xD509ULL, 0xD509ULL)) {
  for (const auto& a : cfg_.axes) {
    Node n(a, cfg_.seed);
    n.position = to_counts(n, a.plant.x0 + a.plant.offset);
    nodes_.push_back(std::move(n));
  }
  if (cfg_.faults.emcy_node == 0 && !cfg_.axes.empty()) cfg_.faults.emcy_node = cfg_.axes[0].node;
  if (cfg_.faults.glitch_node == 0 && !cfg_.axes.empty())
    cfg_.faults.glitch_node = cfg_.axes[0].node;
  for (auto& g : cfg_.faults.glitches) {
    if (g.node == 0 && !cfg_.axes.empty()) g.node = cfg_.axes[0].node;
  }
}

std::int32_t DriveSimulator::to_counts(const Node& n, double metres) const {
  const double c = std::round(metres / n.cfg.position_step);
  // Saturate as a real encoder interface would, instead of wrapping.
  if (!(c < 2147483647.0)) return std::numeric_limits<std::int32_t>::max();
  if (!(c > -2147483648.0)) return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(c);
}

void DriveSimulator::send(can::Bus& bus, const can::Frame& frame, double now) {
  if (cfg_.faults.silent_after > 0.0 && now - start_ >= cfg_.faults.silent_after) return;
  if (cfg_.faults.drop_fraction > 0.0 &&
      std::uniform_real_distribution<double>(0.0, 1.0)(drop_rng_) < cfg_.faults.drop_fraction) {
    ++stats_.frames_dropped;
    return;
  }
  if (!bus.send(frame)) ++stats_.frames_sent;
}

void DriveSimulator::reboot(Node& n, can::Bus& bus, double now) {
  n.sm = ds::DriveStateMachine{};
  n.sm.initialisation_complete();  // Not ready to switch on -> Switch on disabled
  n.controlword = 0;
  n.command = 0;
  n.homed = false;
  n.y0_pending = false;
  n.delayed.clear();
  n.nmt = co::NmtState::boot_up;
  send(bus, co::encode(co::Heartbeat{co::NodeId(n.cfg.node), co::NmtState::boot_up}), now);
  n.nmt = co::NmtState::pre_operational;
}

void DriveSimulator::boot(can::Bus& bus, double now) {
  start_ = now;
  for (auto& n : nodes_) reboot(n, bus, now);
  next_heartbeat_ = now + cfg_.heartbeat_period;
}

void DriveSimulator::on_time(can::Bus& bus, double now) {
  if (now < next_heartbeat_) return;
  const bool stopped =
      cfg_.faults.heartbeat_stop_after > 0.0 && now - start_ >= cfg_.faults.heartbeat_stop_after;
  if (!stopped) {
    for (const auto& n : nodes_)
      send(bus, co::encode(co::Heartbeat{co::NodeId(n.cfg.node), n.nmt}), now);
  }
  // Keep the schedule (no drift), skipping periods that were missed entirely.
  while (next_heartbeat_ <= now) next_heartbeat_ += cfg_.heartbeat_period;
}

void DriveSimulator::on_frame(const can::Frame& frame, can::Bus& bus, double now) {
  const co::DecodeResult r = co::decode(frame);
  if (!r) {
    ++stats_.rejected;
    return;
  }
  if (const auto* nmt = r.get<co::Nmt>()) {
    for (auto& n : nodes_) {
      if (nmt->node && nmt->node->value() != n.cfg.node) continue;
      switch (nmt->command) {
        case co::NmtCommand::start:
          n.nmt = co::NmtState::operational;
          break;
        case co::NmtCommand::stop:
          n.nmt = co::NmtState::stopped;
          break;
        case co::NmtCommand::enter_pre_operational:
          n.nmt = co::NmtState::pre_operational;
          break;
        case co::NmtCommand::reset_node:
        case co::NmtCommand::reset_communication:
          reboot(n, bus, now);
          break;
      }
    }
  } else if (const auto* sync = r.get<co::Sync>()) {
    on_sync(bus, now, sync->counter);
  } else if (const auto* pdo = r.get<co::Rpdo1>()) {
    for (auto& n : nodes_) {
      if (pdo->node.value() != n.cfg.node || n.nmt != co::NmtState::operational) continue;
      const std::uint16_t previous = n.controlword;
      n.sm.on_controlword(pdo->controlword);
      n.controlword = pdo->controlword;
      if (n.sm.state() == ds::State::quick_stop_active)
        n.sm.quick_stop_complete();  // stops at once
      n.command = pdo->command;
      if (n.sm.operation_enabled() && (pdo->controlword & kControlwordHome) != 0 &&
          (previous & kControlwordHome) == 0) {
        // Home and start the next trial: the plant of trial i with its own noise stream.
        n.trial = n.trial < 0 ? cfg_.first_trial : n.trial + 1;
        const PlantSample s0 = n.plant.begin_trial(n.trial);
        n.position = to_counts(n, s0.measured);
        n.sample = 0;
        n.y0_pending = true;
        n.homed = true;
        n.command = 0;  // a homing frame's command is not part of the trial
        n.delayed.clear();
        n.emcy_sent = false;
        ++stats_.homings;
      }
    }
  }
  // Heartbeats, EMCY and TPDOs of other nodes are not for a drive.
}

void DriveSimulator::on_sync(can::Bus& bus, double now, std::uint8_t counter) {
  ++stats_.syncs;
  for (auto& n : nodes_) {
    if (n.nmt != co::NmtState::operational) continue;
    if (n.sm.operation_enabled() && n.homed) {
      if (n.y0_pending) {
        n.y0_pending = false;  // report y(0); no command applied yet
      } else {
        const PlantSample s = n.plant.step(static_cast<double>(n.command) * n.cfg.command_step);
        ++n.sample;
        n.position = to_counts(n, s.measured);
      }
      const DriveFaults& f = cfg_.faults;
      if (n.cfg.node == f.emcy_node && n.trial == f.emcy_trial && n.sample == f.emcy_sample &&
          !n.emcy_sent) {
        n.emcy_sent = true;
        co::Emcy e{co::NodeId(n.cfg.node), f.emcy_code, 0x01, {}};
        send(bus, co::encode(e), now);
        n.sm.fault_detected();
        n.sm.fault_reaction_complete();
        n.homed = false;
      }
    }
    std::int32_t reported = n.position;
    if (n.cfg.node == cfg_.faults.glitch_node && n.trial == cfg_.faults.glitch_trial &&
        n.sample == cfg_.faults.glitch_sample && n.homed) {
      reported = cfg_.faults.glitch_value;
    }
    bool lost = false;
    if (n.homed) {
      for (const auto& g : cfg_.faults.glitches) {
        if (g.node != n.cfg.node || g.trial != n.trial || g.sample != n.sample) continue;
        if (!g.jump) {
          reported = g.value;
        } else {
          const std::int64_t v = static_cast<std::int64_t>(n.position) + g.value;
          reported = static_cast<std::int32_t>(
              std::clamp<std::int64_t>(v, std::numeric_limits<std::int32_t>::min(),
                                       std::numeric_limits<std::int32_t>::max()));
        }
      }
      for (const auto& l : cfg_.faults.losses) {
        if (l.trial == n.trial && n.sample >= l.sample && n.sample < l.sample + l.count)
          lost = true;
      }
    }
    if (lost) {
      ++stats_.frames_dropped;  // the reply to this SYNC never leaves the drive
      continue;
    }
    std::uint16_t status = n.sm.statusword();
    if (n.homed) status |= kStatuswordHomed;
    // The reply echoes the SYNC counter, so that a late one is recognisable as late.
    const can::Frame tpdo =
        co::encode(co::Tpdo1{co::NodeId(n.cfg.node), status, reported, counter});
    if (cfg_.faults.delay_syncs > 0) {
      n.delayed.push_back(tpdo);
      if (static_cast<int>(n.delayed.size()) > cfg_.faults.delay_syncs) {
        send(bus, n.delayed.front(), now);
        n.delayed.pop_front();
      }
    } else {
      send(bus, tpdo, now);
    }
  }
}

void DriveSimulator::run(can::Bus& bus, const std::atomic<bool>& stop) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto now = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  boot(bus, now());
  while (!stop) {
    const double wait = next_deadline() - now();
    pollfd p{bus.fd(), POLLIN, 0};
    const int timeout_ms = wait <= 0.0 ? 0 : static_cast<int>(std::min(wait, 0.05) * 1000.0) + 1;
    ::poll(&p, 1, timeout_ms);
    can::Frame f;
    while (!bus.receive(f, std::chrono::nanoseconds(0))) on_frame(f, bus, now());
    on_time(bus, now());
  }
}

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
  for (auto& a : axes) {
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
    for (const auto& other : c.axes) {
      if (other.node == ax.node)
        a.fail("node", "node id " + std::to_string(ax.node) + " is used twice");
      if (other.name == ax.name) a.fail("name", "axis '" + ax.name + "' is listed twice");
    }
    a.finish();
    c.axes.push_back(ax);
  }
  if (auto f = root.map("faults")) {
    DriveFaults& d = c.faults;
    d.drop_fraction = f->number("drop_fraction", 0.0, Range::half_open(0, 1));
    d.delay_syncs = static_cast<int>(f->integer("delay_syncs", 0, 0, 1000));
    d.heartbeat_stop_after = f->number("heartbeat_stop_after", 0.0, Range::non_negative());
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
    f->finish();
  }
  root.finish();
  return out;
}

}  // namespace akfilc::drive
