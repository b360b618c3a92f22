#include <cmath>

#include <akfilc/drive/commissioning.hpp>

namespace akfilc::drive {

namespace co = can::canopen;
using Op = CommissioningStep::Op;

namespace {

constexpr std::uint32_t kPdoInvalid = 1U << 31;  // COB-ID bit 31: the PDO is not valid
constexpr std::uint32_t kPdoNoRtr = 1U << 30;    // COB-ID bit 30: a drive may set it on its own
constexpr std::uint8_t kSynchronous = 1;         // transmission type: every SYNC
// CiA 306 DataTypes.
constexpr std::uint16_t kI8 = 0x0002, kI32 = 0x0004, kU8 = 0x0005, kU16 = 0x0006, kU32 = 0x0007;
constexpr std::uint32_t kMetre = 0x01;  // CiA 303-2's code of the metre in an SI unit object

std::uint32_t size_mask(std::uint8_t size) noexcept {
  return size >= 4 ? 0xFFFFFFFFU : (1U << (8 * size)) - 1;
}

class Plan {
 public:
  void read(std::uint16_t index, std::uint8_t sub, std::uint16_t type, std::uint32_t expected,
            std::uint32_t mask, bool identity = false) {
    steps.push_back({Op::read, index, sub, size_of(type), expected, mask, identity, type});
  }
  void write(std::uint16_t index, std::uint8_t sub, std::uint16_t type, std::uint32_t value,
             std::uint32_t mask = 0xFFFFFFFFU) {
    steps.push_back({Op::write, index, sub, size_of(type), value, mask, false, type});
  }
  void write(const SdoWrite& w) {
    steps.push_back(
        {Op::write, w.index, w.subindex, w.size, w.value, 0xFFFFFFFFU, false, w.data_type});
  }
  // 0x60A8, optional: a drive that does not report its position unit is not checked.
  void unit(double position_step) {
    steps.push_back({Op::read, 0x60A8, 0, 4, si_unit_position(position_step), 0, false, kU32,
                     CommissioningStep::Check::position_unit, true});
  }
  // 0x607D:01/02, optional: a drive without software limits has nothing to cut the travel.
  void travel(const std::array<std::int32_t, 2>& t) {
    using C = CommissioningStep::Check;
    for (std::uint8_t k = 1; k <= 2; ++k) {
      steps.push_back({Op::read, 0x607D, k, 4, static_cast<std::uint32_t>(t[k - 1U]), 0, false,
                       kI32, k == 1 ? C::travel_min : C::travel_max, true});
    }
  }
  static std::uint8_t size_of(std::uint16_t type) {
    return type == kU32 || type == kI32 ? 4 : type == kU16 ? 2 : 1;
  }
  // CiA 301 7.5.2.36/38: the PDO invalid, its mapping emptied, filled, counted, the PDO valid.
  // `optional`: an entry a drive may not have (refused as not mappable or absent: left out,
  // and the count written after it is one less).
  void pdo(std::uint16_t comm, std::uint32_t cob_id, std::initializer_list<std::uint32_t> entries,
           std::uint32_t optional = 0) {
    const auto map = static_cast<std::uint16_t>(comm + 0x200);
    write(comm, 1, kU32, cob_id | kPdoInvalid, ~kPdoNoRtr);
    write(comm, 2, kU8, kSynchronous);
    write(map, 0, kU8, 0);
    std::uint8_t k = 0;
    for (std::uint32_t e : entries) {
      write(map, ++k, kU32, e);
      steps.back().optional = e == optional;
    }
    write(map, 0, kU8, k);
    write(comm, 1, kU32, cob_id, ~kPdoNoRtr);
  }
  std::vector<CommissioningStep> steps;
};

}  // namespace

void interpolation_period(double period, std::uint8_t& value, std::int8_t& index) noexcept {
  value = 0;
  index = 0;
  for (int e = 0; e >= -6; --e) {
    const double v = period / std::pow(10.0, e);
    const double r = std::round(v);
    if (r >= 1.0 && r <= 255.0 && std::abs(v - r) <= 1e-9 * r) {
      value = static_cast<std::uint8_t>(r);
      index = static_cast<std::int8_t>(e);
      return;
    }
  }
}

std::vector<CommissioningStep> commissioning_plan(const CommissioningConfig& c) {
  Plan p;
  p.read(0x1000, 0, kU32, 0x0192, 0xFFFF);  // device type: the CiA 402 drive profile
  const std::optional<std::uint32_t>* expected[] = {&c.identity.vendor_id, &c.identity.product_code,
                                                    &c.identity.revision, &c.identity.serial};
  for (std::uint8_t k = 1; k <= 4; ++k) {
    const auto& e = *expected[k - 1];
    p.read(0x1018, k, kU32, e.value_or(0), e ? 0xFFFFFFFFU : 0U, true);
  }
  if (c.position_step > 0.0) p.unit(c.position_step);
  p.pdo(0x1400, co::kRpdo1Base + c.node, {0x60400010, co::command_mapping(c.mode)});
  // The sample SYNC counter 0x2001 is this project's own object: a drive without it sends
  // 6 bytes, which the master accepts (canopen.hpp).
  p.pdo(0x1800, co::kTpdo1Base + c.node, {0x60410010, 0x60640020, 0x20010008}, 0x20010008);
  p.write(0x1006, 0, kU32, static_cast<std::uint32_t>(std::llround(c.period * 1e6)));
  std::uint8_t value = 0;
  std::int8_t index = 0;
  interpolation_period(c.period, value, index);
  p.write(0x60C2, 1, kU8, value);
  p.write(0x60C2, 2, kI8, static_cast<std::uint8_t>(index));
  p.write(0x1017, 0, kU16, static_cast<std::uint32_t>(std::llround(c.heartbeat_producer * 1e3)));
  if (c.homing.kind == HomingConfig::Kind::method) {
    p.write(co::kHomingMethodObject, 0, kI8, static_cast<std::uint8_t>(c.homing.method));
    if (c.homing.speed != 0) p.write(co::kHomingSpeedsObject, 1, kU32, c.homing.speed);
  }
  for (const SdoWrite& w : c.writes) p.write(w);
  if (c.travel) p.travel(*c.travel);
  const auto mode = static_cast<std::uint8_t>(c.mode);
  p.write(0x6060, 0, kI8, mode);
  p.read(0x6061, 0, kI8, mode, 0xFF);  // the drive runs the mode written
  return p.steps;
}

std::uint32_t si_unit_position(double position_step) noexcept {
  for (int e = -12; e <= 3; ++e) {
    const double step = std::pow(10.0, e);
    if (std::abs(position_step - step) <= 1e-9 * step)
      return (static_cast<std::uint32_t>(static_cast<std::uint8_t>(e)) << 24) | (kMetre << 16);
  }
  return 0;
}

std::vector<CommissioningStep> mode_switch_plan(std::int8_t mode) {
  Plan p;
  p.write(0x6060, 0, kI8, static_cast<std::uint8_t>(mode));
  p.read(0x6061, 0, kI8, static_cast<std::uint8_t>(mode), 0xFF);
  return p.steps;
}

Commissioning::Commissioning(std::uint8_t node, std::vector<CommissioningStep> plan,
                             SdoTiming timing)
    : node_(node), plan_(std::move(plan)), client_(node, timing) {}

void Commissioning::begin(double now) noexcept {
  (void)now;
  status_ = plan_.empty() ? Status::done : Status::pending;
  at_ = 0;
  reading_back_ = false;
  started_ = false;
  answered_ = false;
  failure_ = {};
  limit_min_ = 0;
  skipped_entries_ = 0;
  client_.reset();
}

std::optional<can::Frame> Commissioning::start_step(double now) noexcept {
  const CommissioningStep& s = plan_[at_];
  started_ = true;
  if (s.op == Op::write && !reading_back_)
    return client_.download_value(s.index, s.subindex, value_of(s), s.size, now);
  return client_.upload(s.index, s.subindex, now);
}

SdoFailure Commissioning::base_failure() const noexcept {
  const CommissioningStep& s = plan_[at_];
  SdoFailure f;
  f.node = node_;
  f.index = s.index;
  f.subindex = s.subindex;
  f.writing = s.op == Op::write && !reading_back_;
  f.attempts = static_cast<std::uint8_t>(client_.attempts());
  return f;
}

void Commissioning::fail_from_client() noexcept {
  failure_ = base_failure();
  failure_.abort_code = client_.abort_code();
  switch (client_.error()) {
    case SdoError::timeout:
      failure_.kind = SdoFailure::Kind::timeout;
      break;
    case SdoError::aborted:
      failure_.kind = SdoFailure::Kind::aborted;
      break;
    case SdoError::protocol:
    case SdoError::none:
      failure_.kind = SdoFailure::Kind::protocol;
      break;
  }
  status_ = Status::failed;
}

void Commissioning::give_up() noexcept {
  if (status_ != Status::pending) return;
  failure_ = base_failure();
  failure_.kind = SdoFailure::Kind::timeout;
  status_ = Status::failed;
}

std::optional<can::Frame> Commissioning::on_time(double now) noexcept {
  if (status_ != Status::pending) return std::nullopt;
  if (!started_) return start_step(now);
  std::optional<can::Frame> out = client_.on_time(now);
  if (client_.status() != SdoClient::Status::failed) return out;
  // A node that has not answered yet may not have booted: ask again until the bring-up's own
  // timeout. Once it has answered, the client's bounded retries decide.
  if (!answered_) return start_step(now);
  fail_from_client();
  return out;
}

std::optional<can::Frame> Commissioning::on_response(const co::Sdo& s, double now) noexcept {
  if (status_ != Status::pending || !started_ || s.node != node_ || s.to_server)
    return std::nullopt;
  answered_ = true;
  std::optional<can::Frame> out = client_.on_response(s, now);
  if (client_.status() == SdoClient::Status::failed) {
    const std::uint32_t code = client_.abort_code();
    namespace ac = co::sdo_abort_code;
    const CommissioningStep& st = plan_[at_];
    const bool absent = code == ac::kNoObject || code == ac::kNoSubindex ||
                        (st.op == Op::write && code == ac::kNotMappable);
    if (st.optional && client_.error() == SdoError::aborted && absent) {
      if (st.op == Op::write) ++skipped_entries_;  // a mapping entry left out
      return next_step(now);                       // the drive has no such object
    }
    fail_from_client();
    return out;
  }
  if (client_.status() == SdoClient::Status::done) return after_transfer(now);
  return out;
}

std::optional<can::Frame> Commissioning::after_transfer(double now) noexcept {
  const CommissioningStep& s = plan_[at_];
  if (s.op == Op::write && !reading_back_) {
    reading_back_ = true;  // every write is read back
    return start_step(now);
  }
  const std::uint32_t v = client_.value();
  if (!check_value(s, v)) return std::nullopt;
  if (s.index == 0x1018 && s.subindex >= 1 && s.subindex <= 4) identity_[s.subindex - 1] = v;
  return next_step(now);
}

bool Commissioning::check_value(const CommissioningStep& s, std::uint32_t v) noexcept {
  using C = CommissioningStep::Check;
  if (s.check == C::travel_min) {
    limit_min_ = static_cast<std::int32_t>(v);  // judged with the maximum: both 0 means none
    return true;
  }
  if (s.check == C::travel_max) return check_travel(s, static_cast<std::int32_t>(v));
  if (s.check == C::position_unit) return check_unit(s, v);
  const std::uint32_t mask = s.mask & size_mask(s.size);
  if (((v ^ value_of(s)) & mask) == 0) return true;
  fail_value(SdoFailure::Kind::mismatch, s.subindex, value_of(s), v, mask);
  failure_.identity = s.identity;
  return false;
}

bool Commissioning::check_travel(const CommissioningStep& s, std::int32_t max) noexcept {
  if (limit_min_ == 0 && max == 0) return true;  // the drive sets no limits
  const auto lowest = static_cast<std::int32_t>(plan_[at_ - 1].value);
  const auto highest = static_cast<std::int32_t>(s.value);
  if (limit_min_ > lowest) {
    fail_value(SdoFailure::Kind::limit, 1, static_cast<std::uint32_t>(lowest),
               static_cast<std::uint32_t>(limit_min_), 0xFFFFFFFFU);
    return false;
  }
  if (max >= highest) return true;
  fail_value(SdoFailure::Kind::limit, 2, s.value, static_cast<std::uint32_t>(max), 0xFFFFFFFFU);
  return false;
}

bool Commissioning::check_unit(const CommissioningStep& s, std::uint32_t v) noexcept {
  // A unit that is no length (increments, revolutions) says nothing about metres per count.
  if (((v >> 16) & 0xFF) != kMetre || v == s.value) return true;
  fail_value(SdoFailure::Kind::unit, 0, s.value, v, 0xFFFFFFFFU);
  return false;
}

void Commissioning::fail_value(SdoFailure::Kind kind, std::uint8_t subindex, std::uint32_t expected,
                               std::uint32_t actual, std::uint32_t mask) noexcept {
  failure_ = base_failure();
  failure_.kind = kind;
  failure_.subindex = subindex;
  failure_.expected = expected;
  failure_.actual = actual;
  failure_.mask = mask;
  status_ = Status::failed;
}

bool Commissioning::is_mapping_count(const CommissioningStep& s) noexcept {
  const bool mapping =
      (s.index >= 0x1600 && s.index < 0x1800) || (s.index >= 0x1A00 && s.index < 0x1C00);
  return mapping && s.subindex == 0 && s.op == Op::write && s.value != 0;
}

std::uint32_t Commissioning::value_of(const CommissioningStep& s) const noexcept {
  return is_mapping_count(s) ? s.value - skipped_entries_ : s.value;
}

std::optional<can::Frame> Commissioning::next_step(double now) noexcept {
  if (is_mapping_count(plan_[at_])) skipped_entries_ = 0;  // the next PDO starts afresh
  ++at_;
  reading_back_ = false;
  if (at_ == plan_.size()) {
    status_ = Status::done;
    return std::nullopt;
  }
  return start_step(now);
}

}  // namespace akfilc::drive
