#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <poll.h>

#include <akfilc/simulation/drive_sim.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace akfilc::drive {

namespace co = can::canopen;
namespace ds = can::cia402;

DriveSimulator::DriveSimulator(DriveSimConfig config)
    : cfg_(std::move(config)), drop_rng_(mix_seed(cfg_.seed, 0xD509ULL, 0xD509ULL)) {
  for (const auto& a : cfg_.axes) {
    Node n(a, cfg_.seed, cfg_);
    n.od = make_drive_dictionary(a.node, cfg_.identity, cfg_.heartbeat_period, a.software_limits,
                                 si_unit_position(a.position_step));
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
  // Reset node and reset communication both bring the dictionary back to its power-on values:
  // what the master configured is gone, as on a real drive without a stored configuration.
  n.od = make_drive_dictionary(n.cfg.node, cfg_.identity, cfg_.heartbeat_period,
                               n.cfg.software_limits, si_unit_position(n.cfg.position_step));
  n.sdo = SdoServer(n.cfg.node, cfg_.faults.sdo);
  n.nmt = co::NmtState::boot_up;
  send(bus, co::encode(co::Heartbeat{co::NodeId(n.cfg.node), co::NmtState::boot_up}), now);
  n.nmt = co::NmtState::pre_operational;
  n.next_heartbeat = now + heartbeat_period(n);
}

double DriveSimulator::heartbeat_period(const Node& n) const {
  return static_cast<double>(n.od.get(0x1017, 0)) * 1e-3;  // 0x1017: ms, 0 = no heartbeat
}

double DriveSimulator::next_deadline() const {
  double next = start_ + 1e9;
  for (const auto& n : nodes_) {
    if (heartbeat_period(n) > 0.0) next = std::min(next, n.next_heartbeat);
  }
  return next;
}

void DriveSimulator::boot(can::Bus& bus, double now) {
  start_ = now;
  for (auto& n : nodes_) reboot(n, bus, now);
}

void DriveSimulator::on_time(can::Bus& bus, double now) {
  const DriveFaults& f = cfg_.faults;
  // Stopped by time, or by progress (a point in the run however long the daemon took to get there).
  const bool stopped =
      (f.heartbeat_stop_after > 0.0 && now - start_ >= f.heartbeat_stop_after) ||
      std::any_of(nodes_.begin(), nodes_.end(), [&f](const Node& n) {
        return f.heartbeat_stop_trial >= 0 &&
               (n.trial > f.heartbeat_stop_trial ||
                (n.trial == f.heartbeat_stop_trial && n.sample >= f.heartbeat_stop_sample));
      });
  for (auto& n : nodes_) {
    const double period = heartbeat_period(n);
    if (period <= 0.0 || now < n.next_heartbeat) continue;
    if (!stopped) send(bus, co::encode(co::Heartbeat{co::NodeId(n.cfg.node), n.nmt}), now);
    // Keep the schedule (no drift), skipping periods that were missed entirely.
    while (n.next_heartbeat <= now) n.next_heartbeat += period;
  }
}

void DriveSimulator::on_nmt(const co::Nmt& nmt, can::Bus& bus, double now) {
  for (auto& n : nodes_) {
    if (nmt.node && nmt.node->value() != n.cfg.node) continue;
    switch (nmt.command) {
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
}

void DriveSimulator::on_rpdo(const co::Rpdo1& pdo) {
  for (auto& n : nodes_) {
    if (pdo.node.value() != n.cfg.node || n.nmt != co::NmtState::operational) continue;
    // Only a valid RPDO mapped as the codec's layout reaches the application.
    if ((static_cast<std::uint32_t>(n.od.get(0x1400, 1)) & kPdoInvalid) != 0 ||
        n.od.get(0x1600, 0) != 2)
      continue;
    const std::uint16_t previous = n.controlword;
    n.sm.on_controlword(pdo.controlword);
    n.controlword = pdo.controlword;
    if (n.sm.state() == ds::State::quick_stop_active) n.sm.quick_stop_complete();  // stops at once
    n.command = pdo.command;
    if (n.sm.operation_enabled() && (pdo.controlword & kControlwordHome) != 0 &&
        (previous & kControlwordHome) == 0) {
      if (n.od.get(0x6060, 0) == co::kModeHoming) {
        start_homing(n);
      } else {
        home(n);
      }
    }
  }
}

void DriveSimulator::home(Node& n) {
  // Start the next trial: the plant of trial i with its own noise stream.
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

void DriveSimulator::start_homing(Node& n) {
  n.homing_attained = false;
  n.homing_error = false;
  n.homing_moving = false;
  const DriveFaults::Homing& f = cfg_.faults.homing;
  const unsigned node = f.node == 0 && !cfg_.axes.empty() ? cfg_.axes[0].node : f.node;
  const int next = n.trial < 0 ? cfg_.first_trial : n.trial + 1;
  if (f.kind != DriveFaults::Homing::Kind::none && node == n.cfg.node &&
      (f.trial < 0 || f.trial == next)) {
    n.homing_error = f.kind == DriveFaults::Homing::Kind::error;  // a stall never attains
    return;
  }
  const auto method = n.od.get(co::kHomingMethodObject, 0);
  if (method == 35 || method == 37) {
    home(n);  // the current position is home: no move
    n.homing_attained = true;
  } else if (method == 0) {
    n.homing_error = true;  // no method selected
  } else {
    n.homing_moving = true;  // to the switch at x0 first
  }
}

void DriveSimulator::step_homing(Node& n) {
  const double period_s = static_cast<double>(n.od.get(0x1006, 0)) * 1e-6;
  const double speed = static_cast<double>(n.od.get(co::kHomingSpeedsObject, 1));  // counts/s
  const auto step =
      static_cast<std::int64_t>(std::max(1.0, speed * (period_s > 0.0 ? period_s : 0.01)));
  const std::int64_t target = to_counts(n, n.cfg.plant.x0);
  const std::int64_t d = target - n.position;
  if (std::llabs(d) <= step) {
    n.homing_moving = false;
    home(n);
    n.homing_attained = true;
    return;
  }
  n.position = static_cast<std::int32_t>(n.position + (d > 0 ? step : -step));
}

std::uint16_t DriveSimulator::statusword(const Node& n) const {
  std::uint16_t s = n.sm.statusword();
  if (n.od.get(0x6060, 0) == co::kModeHoming) {
    if (n.homing_attained) s |= ds::sw::kHomingAttained | ds::sw::kTargetReached;
    if (n.homing_error) s |= ds::sw::kHomingError | ds::sw::kTargetReached;
  } else if (n.homed) {
    s |= kStatuswordHomed;
  }
  return s;
}

void DriveSimulator::on_sdo(const co::Sdo& sdo, can::Bus& bus, double now) {
  for (auto& n : nodes_) {
    // SDO works in pre-operational and operational (CiA 301 table 38), not in stopped.
    if (sdo.node != n.cfg.node || n.nmt == co::NmtState::stopped) continue;
    n.od.set(co::kStatuswordObject, 0, statusword(n));
    n.od.set(co::kPositionActualValueObject, 0, n.position);
    n.od.set(co::kControlwordObject, 0, n.controlword);
    n.od.set(co::command_object(static_cast<std::int8_t>(n.od.get(0x6060, 0))), 0, n.command);
    std::uint32_t written = 0;
    const auto reply = n.sdo.on_request(sdo, n.od, written);
    if (written == 0x606000) n.od.set(0x6061, 0, n.od.get(0x6060, 0));  // the mode is active
    if (written == 0x101700) n.next_heartbeat = now + heartbeat_period(n);
    if (reply) send(bus, *reply, now);
  }
}

void DriveSimulator::on_frame(const can::Frame& frame, can::Bus& bus, double now) {
  const co::DecodeResult r = co::decode(frame);
  if (!r) {
    ++stats_.rejected;
    return;
  }
  if (const auto* nmt = r.get<co::Nmt>()) {
    on_nmt(*nmt, bus, now);
  } else if (const auto* sync = r.get<co::Sync>()) {
    on_sync(bus, now, sync->counter);
  } else if (const auto* pdo = r.get<co::Rpdo1>()) {
    on_rpdo(*pdo);
  } else if (const auto* sdo = r.get<co::Sdo>()) {
    if (sdo->to_server) on_sdo(*sdo, bus, now);
  }
  // Heartbeats, EMCY, TPDOs and SDO responses of other nodes are not for a drive.
}

double DriveSimulator::plant_input(const Node& n) const {
  // RPDO1's command moves the plant only as the object its mode uses: the drive command (0x6060 =
  // -1) in command_step units, or in csp the target position in position units (as 0x6064), the
  // set-point of the servo loop that the scenario's plant then stands for.
  const auto mode = static_cast<std::int8_t>(n.od.get(0x6060, 0));
  if (mode != co::kModeDriveCommand && mode != co::kModeCsp) return 0.0;
  if (static_cast<std::uint32_t>(n.od.get(0x1600, 2)) != co::command_mapping(mode)) return 0.0;
  const double step = mode == co::kModeCsp ? n.cfg.position_step : n.cfg.command_step;
  return static_cast<double>(n.command) * step;
}

void DriveSimulator::on_sync(can::Bus& bus, double now, std::uint8_t counter) {
  ++stats_.syncs;
  for (auto& n : nodes_) {
    if (n.nmt != co::NmtState::operational) continue;
    // In homing mode the plant's trial has not begun: SYNC only paces the homing move.
    const bool in_trial = n.homed && n.od.get(0x6060, 0) != co::kModeHoming;
    if (n.sm.operation_enabled() && n.homing_moving && !in_trial) step_homing(n);
    if (n.sm.operation_enabled() && in_trial) {
      if (n.y0_pending) {
        n.y0_pending = false;  // report y(0); no command applied yet
      } else {
        const double u = plant_input(n);
        const PlantSample s = n.plant.step(u);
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
        n.sample == cfg_.faults.glitch_sample && in_trial) {
      reported = cfg_.faults.glitch_value;
    }
    bool lost = false;
    if (in_trial) {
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
    send_tpdo(n, bus, now, reported, counter);
  }
}

void DriveSimulator::send_tpdo(Node& n, can::Bus& bus, double now, std::int32_t reported,
                               std::uint8_t counter) {
  // TPDO1 goes out only while valid; 3 mapped objects carry the SYNC counter, 2 do not.
  const std::int64_t mapped = n.od.get(0x1A00, 0);
  if ((static_cast<std::uint32_t>(n.od.get(0x1800, 1)) & kPdoInvalid) != 0 || mapped < 2) return;
  const std::uint16_t status = statusword(n);
  // The reply echoes the SYNC counter, so that a late one is recognisable as late.
  can::Frame tpdo = co::encode(
      co::Tpdo1{co::NodeId(n.cfg.node), status, reported, mapped == 3 ? counter : std::uint8_t{0}});
  // A PDO is as long as its mapping (CiA 301): with 0x2001 mapped, 7 bytes also after a SYNC
  // without a counter (0x2001 then reads 0); a consumer discards a shorter one (python-canopen).
  if (mapped == 3 && tpdo.dlc == co::kPdo1Dlc) {
    tpdo.dlc = co::kPdo1Dlc + 1;
    tpdo.data[co::kPdo1Dlc] = 0;
  }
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

void DriveSimulator::run(can::Bus& bus, const std::atomic<bool>& stop,
                         const std::function<void()>& each) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  auto now = [&] { return std::chrono::duration<double>(clock::now() - t0).count(); };
  boot(bus, now());
  while (!stop) {
    if (each) each();
    const double wait = next_deadline() - now();
    pollfd p{bus.fd(), POLLIN, 0};
    const int timeout_ms = wait <= 0.0 ? 0 : static_cast<int>(std::min(wait, 0.05) * 1000.0) + 1;
    ::poll(&p, 1, timeout_ms);
    can::Frame f;
    while (!bus.receive(f, std::chrono::nanoseconds(0))) on_frame(f, bus, now());
    on_time(bus, now());
  }
}

}  // namespace akfilc::drive
