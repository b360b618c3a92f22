#include <akfilc/can/cia402.hpp>
#include <akfilc/drive/homing.hpp>

namespace akfilc::drive {

namespace ds = can::cia402;

AxisHoming::AxisHoming(std::uint8_t node, std::int8_t cyclic_mode, HomingConfig config,
                       SdoTiming timing)
    : cfg_(config),
      to_homing_(node, mode_switch_plan(can::canopen::kModeHoming), timing),
      to_cyclic_(node, mode_switch_plan(cyclic_mode), timing) {}

void AxisHoming::begin(double now) noexcept {
  failure_ = Failure::none;
  sdo_failure_ = {};
  statusword_ = 0;
  replies_ = 0;
  started_ = now;
  if (!by_method()) {
    step_ = Step::done;
    return;
  }
  step_ = Step::to_homing_mode;
  to_homing_.begin(now);
}

AxisHoming::Status AxisHoming::status() const noexcept {
  switch (step_) {
    case Step::idle:
      return Status::idle;
    case Step::done:
      return Status::done;
    case Step::failed:
      return Status::failed;
    default:
      return Status::pending;
  }
}

std::uint16_t AxisHoming::controlword() const noexcept {
  return step_ == Step::homing ? ds::cw::kEnableOperationCommand | ds::cw::kHomingStart
                               : ds::cw::kEnableOperationCommand;
}

void AxisHoming::fail(Failure f) noexcept {
  failure_ = f;
  step_ = Step::failed;
}

Commissioning* AxisHoming::mode_switch() noexcept {
  if (step_ == Step::to_homing_mode) return &to_homing_;
  if (step_ == Step::to_cyclic_mode) return &to_cyclic_;
  return nullptr;
}

void AxisHoming::after_transfer() noexcept {
  const Commissioning* c = mode_switch();
  if (c == nullptr) return;
  if (c->status() == Commissioning::Status::failed) {
    sdo_failure_ = c->failure();
    fail(Failure::sdo);
  } else if (c->status() == Commissioning::Status::done) {
    step_ = step_ == Step::to_homing_mode ? Step::homing : Step::done;
    replies_ = 0;
    edge_sent_ = false;
  }
}

std::optional<can::Frame> AxisHoming::on_time(double now) noexcept {
  if (status() != Status::pending) return std::nullopt;
  Commissioning* c = mode_switch();
  if (now - started_ > cfg_.timeout) {
    // Out of time: in a mode switch, the transfer in progress is the reason.
    if (c != nullptr) {
      c->give_up();
      sdo_failure_ = c->failure();
    }
    fail(Failure::timeout);
    return std::nullopt;
  }
  if (c == nullptr) return std::nullopt;
  std::optional<can::Frame> f = c->on_time(now);
  after_transfer();
  return f;
}

std::optional<can::Frame> AxisHoming::on_response(const can::canopen::Sdo& s, double now) noexcept {
  Commissioning* c = mode_switch();
  if (c == nullptr) return std::nullopt;
  std::optional<can::Frame> f = c->on_response(s, now);
  after_transfer();
  return f;
}

void AxisHoming::on_feedback(std::uint16_t statusword, double now) noexcept {
  if (step_ != Step::homing || !edge_sent_) return;
  // The reply to the SYNC that followed the start edge may predate it (a synchronous RPDO acts
  // at that SYNC), and a drive keeps bit 12 from its last homing: from the next reply on, the
  // statusword is the new homing's.
  if (++replies_ < 2) return;
  statusword_ = statusword;
  if ((statusword & ds::sw::kHomingError) != 0) {
    fail(Failure::error);
  } else if ((statusword & ds::sw::kHomingAttained) != 0 &&
             (statusword & ds::sw::kTargetReached) != 0) {
    step_ = Step::to_cyclic_mode;
    to_cyclic_.begin(now);
  }
}

}  // namespace akfilc::drive
