#include <chrono>
#include <cmath>
#include <stdexcept>
#include <time.h>

#include <akfilc/drive/can_master.hpp>

namespace akfilc::drive {

namespace co = can::canopen;
namespace ds = can::cia402;

double monotonic_seconds() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

void sleep_for(double seconds) {
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(seconds))
          .count();
  struct timespec ts {};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  nanosleep(&ts, nullptr);
}

}  // namespace

std::string_view to_string(MasterFault f) noexcept {
  switch (f) {
    case MasterFault::none:
      return "none";
    case MasterFault::heartbeat_lost:
      return "heartbeat lost";
    case MasterFault::emcy:
      return "EMCY";
    case MasterFault::drive_fault:
      return "drive fault";
    case MasterFault::bus_off:
      return "bus off";
    case MasterFault::error_passive:
      return "bus error-passive";
    case MasterFault::boot_up:
      return "unexpected boot-up";
    case MasterFault::commissioning:
      return "drive commissioning failed";
    case MasterFault::homing_error:
      return "homing error";
    case MasterFault::homing_timeout:
      return "homing timeout";
    case MasterFault::homing_mode:
      return "homing mode switch failed";
  }
  return "?";
}

CanMaster::CanMaster(can::Bus& bus, MasterConfig config)
    : bus_(bus), config_(std::move(config)), axes_count_(config_.axes.size()) {
  if (axes_count_ == 0 || axes_count_ > kMaxAxes) {
    throw std::invalid_argument("CAN master: 1.." + std::to_string(kMaxAxes) + " axes");
  }
  for (std::size_t j = 0; j < axes_count_; ++j) {
    const MasterAxisConfig& a = config_.axes[j];
    if (!co::NodeId::is_valid(a.node))
      throw std::invalid_argument("CAN master: node id out of 1..127");
    CommissioningConfig c;
    c.node = a.node;
    c.period = config_.period;
    c.heartbeat_producer = config_.heartbeat_producer;
    c.identity = a.identity;
    c.writes = a.sdo;
    c.mode = a.mode;
    c.travel = a.travel;
    c.position_step = a.position_step;
    c.homing = a.homing;
    const auto node = static_cast<std::uint8_t>(a.node);
    commission_[j] = Commissioning(node, commissioning_plan(c), config_.sdo);
    homing_[j] = AxisHoming(node, a.mode, a.homing, config_.sdo);
  }
}

int CanMaster::axis_of(unsigned node) const noexcept {
  for (std::size_t j = 0; j < axes_count_; ++j) {
    if (config_.axes[j].node == node) return static_cast<int>(j);
  }
  return -1;
}

void CanMaster::raise(MasterFault f, int axis, std::uint16_t code, std::uint8_t reg) noexcept {
  if (fault_.fault != MasterFault::none) return;  // the first fault is the reason
  fault_ = {f, axis, code, reg, 0.0, {}};
}

void CanMaster::on_sdo(const co::Sdo& s, double now) noexcept {
  const int j = axis_of(s.node);
  if (j < 0 || s.to_server) return;
  const auto axis = static_cast<std::size_t>(j);
  if (!running_) {
    send_if(commission_[axis].on_response(s, now));
  } else if (homing_active_) {
    send_if(homing_[axis].on_response(s, now));  // a mode switch of the homing
  }
}

bool CanMaster::commission_step(double now) noexcept {
  bool all = true;
  for (std::size_t j = 0; j < axes_count_; ++j) {
    Commissioning& c = commission_[j];
    send_if(c.on_time(now));
    if (c.status() == Commissioning::Status::failed && !faulted()) {
      raise(MasterFault::commissioning, static_cast<int>(j));
      fault_.sdo = c.failure();
    }
    all = all && c.status() == Commissioning::Status::done;
  }
  return all;
}

void CanMaster::handle(const can::Frame& frame, double now) noexcept {
  const co::DecodeResult r = decoder_.decode(frame);
  if (!r) return;  // counted by the decoder; never acted on
  if (const auto* t = r.get<co::Tpdo1>()) {
    const int j = axis_of(t->node.value());
    if (j < 0) return;
    // Every TPDO1 tells the drive's latest state (bring-up, drive faults); only the reply to
    // the last SYNC is its sample.
    AxisFeedback& fb = feedback_[static_cast<std::size_t>(j)];
    fb.statusword = t->statusword;
    ++fb.received;
    if (running_ && (t->statusword & ds::sw::kFault) != 0) raise(MasterFault::drive_fault, j);
    if (t->sync_counter != 0 && t->sync_counter != sync_counter_) {
      ++late_;  // the reply to an earlier SYNC: never taken for the current sample
      return;
    }
    fb.fresh = true;
    fb.counts = t->position;
    fb.position =
        static_cast<double>(t->position) * config_.axes[static_cast<std::size_t>(j)].position_step;
  } else if (const auto* h = r.get<co::Heartbeat>()) {
    const int j = axis_of(h->node.value());
    if (j < 0) return;
    last_heartbeat_[static_cast<std::size_t>(j)] = now;
    heartbeat_seen_[static_cast<std::size_t>(j)] = true;
    if (running_ && h->state == co::NmtState::boot_up) raise(MasterFault::boot_up, j);
    // A node that boots during the bring-up has lost what it was configured with.
    if (!running_ && h->state == co::NmtState::boot_up)
      commission_[static_cast<std::size_t>(j)].begin(now);
  } else if (const auto* s = r.get<co::Sdo>()) {
    on_sdo(*s, now);
  } else if (const auto* e = r.get<co::Emcy>()) {
    const int j = axis_of(e->node.value());
    if (j >= 0 && e->error_code != 0) raise(MasterFault::emcy, j, e->error_code, e->error_register);
  }
}

void CanMaster::poll(double now) noexcept {
  can::Frame frame;
  while (!bus_.receive(frame, std::chrono::nanoseconds(0))) handle(frame, now);
  // The bus itself: bus-off means no frame reaches the drives any more; error-passive that the
  // controller's error counters passed 127, i.e. frames are failing often enough that the next
  // step is bus-off. A machine in motion stops at the first of the two.
  const can::BusState bs = bus_.status().state;
  if (bs == can::BusState::bus_off) raise(MasterFault::bus_off, -1);
  if (bs == can::BusState::error_passive) raise(MasterFault::error_passive, -1);
}

bool CanMaster::commissioning_pending() const noexcept {
  for (std::size_t j = 0; j < axes_count_; ++j) {
    if (commission_[j].status() == Commissioning::Status::pending) return true;
  }
  return false;
}

void CanMaster::await_commissioning(double now, std::chrono::nanoseconds budget) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + budget;
  can::Frame frame;
  while (!running_ && !faulted() && commissioning_pending()) {
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left <= std::chrono::nanoseconds(0) || bus_.receive(frame, left)) return;
    handle(frame, now);  // an answer sends the next request at once (on_sdo)
  }
}

void CanMaster::check_heartbeats(double now, bool after_stall) noexcept {
  const bool grace = after_stall && !heartbeat_deferred_;
  heartbeat_deferred_ = false;
  for (std::size_t j = 0; j < axes_count_; ++j) {
    const double silence = now - last_heartbeat_[j];
    if (silence <= config_.heartbeat_timeout) continue;
    if (grace) {
      heartbeat_deferred_ = true;  // judged at the next call, whatever its timing
      continue;
    }
    if (fault_.fault == MasterFault::none) {
      raise(MasterFault::heartbeat_lost, static_cast<int>(j));
      fault_.silence = silence;
    }
  }
}

void CanMaster::send_commands(const double* u) noexcept {
  for (std::size_t j = 0; j < axes_count_; ++j) {
    double c = std::round(u[j] / config_.axes[j].command_step);
    if (!(c <= 2147483647.0 && c >= -2147483648.0)) {
      ++clamped_;
      c = std::isnan(c) ? 0.0 : (c > 0 ? 2147483647.0 : -2147483648.0);
    }
    (void)bus_.send(co::encode(co::Rpdo1{co::NodeId(config_.axes[j].node), controlword_[j],
                                         static_cast<std::int32_t>(c)}));
  }
}

void CanMaster::send_sync() noexcept {
  // The CiA 301 counter, 1..240 and round again, which the drives echo in TPDO1 (0x2001:00):
  // poll() discards a reply to an older SYNC as late. (A SYNC without it, counter 0, made the
  // drives echo none, and a late reply was taken for the current sample.)
  sync_counter_ = sync_counter_ >= co::kSyncCounterMax ? 1 : sync_counter_ + 1;
  (void)bus_.send(co::encode(co::Sync{sync_counter_}));
}

void CanMaster::take_feedback() noexcept {
  for (std::size_t j = 0; j < axes_count_; ++j) feedback_[j].fresh = false;
}

bool CanMaster::all_fresh() const noexcept {
  for (std::size_t j = 0; j < axes_count_; ++j) {
    if (!feedback_[j].fresh) return false;
  }
  return true;
}

bool CanMaster::bring_up(double period, double timeout) {
  begin_bring_up(monotonic_seconds(), timeout);
  while (true) {
    const double now = monotonic_seconds();
    poll(now);
    const BringUp r = bring_up_step(now);
    if (r != BringUp::pending) return r == BringUp::done;
    sleep_for(period);
  }
}

void CanMaster::begin_bring_up(double now, double timeout) noexcept {
  bring_up_start_ = now;
  bring_up_timeout_ = timeout;
  last_nmt_ = -1.0;
  running_ = false;
  homing_active_ = false;  // a homing a fault cut short is over
  heartbeat_deferred_ = false;
  for (std::size_t j = 0; j < axes_count_; ++j) {
    last_heartbeat_[j] = now;
    commission_[j].begin(now);
  }
}

CanMaster::BringUp CanMaster::bring_up_step(double now) noexcept {
  if (faulted()) return BringUp::failed;
  if (now - bring_up_start_ >= bring_up_timeout_) {
    // Out of time while commissioning: the transfer that did not finish is the reason.
    for (std::size_t j = 0; j < axes_count_ && !faulted(); ++j) {
      commission_[j].give_up();
      if (commission_[j].status() == Commissioning::Status::failed) {
        raise(MasterFault::commissioning, static_cast<int>(j));
        fault_.sdo = commission_[j].failure();
      }
    }
    return BringUp::failed;
  }
  // Nothing that could move a drive (NMT start, PDOs, SYNC) before every node is configured.
  if (!commission_step(now)) return faulted() ? BringUp::failed : BringUp::pending;
  // NMT start until every node answers SYNC with TPDO1 (they only do once operational): a
  // drive that boots after the master, or missed the first command, still comes up.
  bool all_talking = true;
  for (std::size_t j = 0; j < axes_count_; ++j)
    all_talking = all_talking && feedback_[j].received > 0;
  if (!all_talking && now - last_nmt_ >= 0.1) {
    (void)bus_.send(co::encode(co::Nmt{co::NmtCommand::start, std::nullopt}));
    last_nmt_ = now;
  }
  bool all = true;
  for (std::size_t j = 0; j < axes_count_; ++j) {
    const auto st = ds::state_from_statusword(feedback_[j].statusword);
    const bool enabled = feedback_[j].received > 0 && st == ds::State::operation_enabled;
    all = all && enabled;
    controlword_[j] = drive_[j].toward_operation_enabled(feedback_[j].statusword,
                                                         ds::DriveMaster::FaultPolicy::reset);
  }
  if (all) {
    running_ = true;
    // The heartbeat consumer starts now for a node not heard yet (its producer may only start
    // with NMT start).
    for (std::size_t j = 0; j < axes_count_; ++j) {
      if (!heartbeat_seen_[j]) last_heartbeat_[j] = now;
    }
    return BringUp::done;
  }
  const double zero[kMaxAxes] = {};
  send_commands(zero);
  send_sync();
  return BringUp::pending;
}

void CanMaster::recover(double now, double timeout) noexcept {
  fault_ = {};
  for (std::size_t j = 0; j < axes_count_; ++j) {
    // Only what arrives from now on counts: a drive that was restarted must answer afresh.
    feedback_[j] = {};
    heartbeat_seen_[j] = false;
    drive_[j] = {};
  }
  begin_bring_up(now, timeout);
}

void CanMaster::begin_homing(double now) noexcept {
  homing_active_ = true;
  for (std::size_t j = 0; j < axes_count_; ++j) homing_[j].begin(now);
}

void CanMaster::raise_homing(std::size_t axis) noexcept {
  const AxisHoming& h = homing_[axis];
  const MasterFault f = h.failure() == AxisHoming::Failure::error     ? MasterFault::homing_error
                        : h.failure() == AxisHoming::Failure::timeout ? MasterFault::homing_timeout
                                                                      : MasterFault::homing_mode;
  raise(f, static_cast<int>(axis), h.statusword());
  fault_.sdo = h.sdo_failure();
}

CanMaster::Homing CanMaster::homing_step(double now) noexcept {
  if (faulted()) return Homing::failed;
  if (!homing_active_) return Homing::done;
  // While a drive homes, csp holds the target at the position it reports: the target the
  // drive finds when the cyclic mode is back is where it stands, not a jump.
  double hold[kMaxAxes] = {};
  bool all = true;
  bool sync = false;
  for (std::size_t j = 0; j < axes_count_; ++j) {
    AxisHoming& h = homing_[j];
    if (feedback_[j].fresh) h.on_feedback(feedback_[j].statusword, now);
    send_if(h.on_time(now));
    if (h.status() == AxisHoming::Status::failed) {
      raise_homing(j);
      return Homing::failed;
    }
    all = all && h.status() == AxisHoming::Status::done;
    sync = sync || h.wants_sync();
    controlword_[j] = h.controlword();
    if (config_.axes[j].mode == co::kModeCsp) hold[j] = feedback_[j].position;
  }
  take_feedback();
  if (all) {
    // Every axis homed by method is back in its cyclic mode: now the edge axes' edge.
    for (std::size_t j = 0; j < axes_count_; ++j) {
      if (!homing_[j].by_method()) controlword_[j] |= kControlwordHome;
    }
  }
  send_commands(hold);
  for (std::size_t j = 0; j < axes_count_; ++j) {
    homing_[j].commanded();
    controlword_[j] = ds::cw::kEnableOperationCommand;
  }
  if (!all) {
    if (sync) send_sync();
    return Homing::pending;
  }
  homing_active_ = false;
  return Homing::done;
}

bool CanMaster::home(double now, double period) {
  begin_homing(now);
  while (true) {
    poll(now);
    const Homing h = homing_step(now);
    if (h != Homing::pending) return h == Homing::done;
    sleep_for(period);
    now = monotonic_seconds();
  }
}

void CanMaster::quick_stop() noexcept {
  const double zero[kMaxAxes] = {};
  for (std::size_t j = 0; j < axes_count_; ++j) controlword_[j] = drive_[j].quick_stop();
  send_commands(zero);
  running_ = false;
}

void CanMaster::disable() noexcept {
  const double zero[kMaxAxes] = {};
  for (std::size_t j = 0; j < axes_count_; ++j) controlword_[j] = drive_[j].disable_voltage();
  send_commands(zero);
  running_ = false;
}

void CanMaster::fault_reset() noexcept {
  const double zero[kMaxAxes] = {};
  for (std::size_t j = 0; j < axes_count_; ++j) controlword_[j] = drive_[j].fault_reset();
  send_commands(zero);
}

}  // namespace akfilc::drive
