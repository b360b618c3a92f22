#include <akfilc/can/canopen.hpp>

namespace akfilc::can::canopen {

namespace {

void put_u16(Frame& f, std::size_t at, std::uint16_t v) noexcept {
  f.data[at] = static_cast<std::uint8_t>(v & 0xFF);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}

void put_i32(Frame& f, std::size_t at, std::int32_t v) noexcept {
  const auto u = static_cast<std::uint32_t>(v);  // two's complement, as CANopen specifies
  for (std::size_t i = 0; i < 4; ++i) {
    f.data[at + i] = static_cast<std::uint8_t>(u >> (8 * i));
  }
}

std::uint16_t get_u16(const Frame& f, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}

std::int32_t get_i32(const Frame& f, std::size_t at) noexcept {
  std::uint32_t u = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    u |= static_cast<std::uint32_t>(f.data[at + i]) << (8 * i);
  }
  return static_cast<std::int32_t>(u);
}

Frame frame(std::uint32_t id, std::uint8_t dlc) noexcept {
  Frame f;
  f.id = id;
  f.dlc = dlc;
  return f;
}

bool known_nmt_command(std::uint8_t c) noexcept {
  switch (static_cast<NmtCommand>(c)) {
    case NmtCommand::start:
    case NmtCommand::stop:
    case NmtCommand::enter_pre_operational:
    case NmtCommand::reset_node:
    case NmtCommand::reset_communication:
      return true;
  }
  return false;
}

bool known_nmt_state(std::uint8_t s) noexcept {
  switch (static_cast<NmtState>(s)) {
    case NmtState::boot_up:
    case NmtState::stopped:
    case NmtState::operational:
    case NmtState::pre_operational:
      return true;
  }
  return false;
}

// PDOs: shorter than the mapping is a truncated PDO (CiA 301 EMCY 0x8210), longer is refused too,
// since this mapping fills the frame exactly and extra bytes mean a different mapping.
std::optional<Reject> check_pdo_length(const Frame& f) noexcept {
  if (f.dlc < kPdo1Dlc) {
    return Reject::truncated_pdo;
  }
  if (f.dlc > kPdo1Dlc) {
    return Reject::wrong_dlc;
  }
  return std::nullopt;
}

}  // namespace

Frame encode(const Nmt& m) noexcept {
  Frame f = frame(kNmtId, 2);
  f.data[0] = static_cast<std::uint8_t>(m.command);
  f.data[1] = m.node ? m.node->value() : 0;
  return f;
}

Frame encode(const Sync& m) noexcept {
  if (m.counter == 0) {
    return frame(kSyncId, 0);
  }
  Frame f = frame(kSyncId, 1);
  f.data[0] = m.counter;
  return f;
}

Frame encode(const Heartbeat& m) noexcept {
  Frame f = frame(kHeartbeatBase + m.node.value(), 1);
  f.data[0] = static_cast<std::uint8_t>(m.state);
  return f;
}

Frame encode(const Emcy& m) noexcept {
  Frame f = frame(kEmcyBase + m.node.value(), 8);
  put_u16(f, 0, m.error_code);
  f.data[2] = m.error_register;
  for (std::size_t i = 0; i < m.manufacturer.size(); ++i) {
    f.data[3 + i] = m.manufacturer[i];
  }
  return f;
}

Frame encode(const Rpdo1& m) noexcept {
  Frame f = frame(kRpdo1Base + m.node.value(), kPdo1Dlc);
  put_u16(f, 0, m.controlword);
  put_i32(f, 2, m.command);
  return f;
}

Frame encode(const Tpdo1& m) noexcept {
  Frame f = frame(kTpdo1Base + m.node.value(), m.sync_counter == 0 ? kPdo1Dlc : kPdo1Dlc + 1);
  put_u16(f, 0, m.statusword);
  put_i32(f, 2, m.position);
  if (m.sync_counter != 0) {
    f.data[kPdo1Dlc] = m.sync_counter;
  }
  return f;
}

Frame encode(const Message& m) noexcept {
  // get_if rather than std::visit, which may throw bad_variant_access: a Message is never
  // valueless (its alternatives cannot throw), so the last line is never reached.
  if (const auto* x = std::get_if<Nmt>(&m)) {
    return encode(*x);
  }
  if (const auto* x = std::get_if<Sync>(&m)) {
    return encode(*x);
  }
  if (const auto* x = std::get_if<Heartbeat>(&m)) {
    return encode(*x);
  }
  if (const auto* x = std::get_if<Emcy>(&m)) {
    return encode(*x);
  }
  if (const auto* x = std::get_if<Rpdo1>(&m)) {
    return encode(*x);
  }
  if (const auto* x = std::get_if<Tpdo1>(&m)) {
    return encode(*x);
  }
  return Frame{};
}

DecodeResult decode(const Frame& f) noexcept {
  if (f.error) {
    return Reject::error_frame;
  }
  if (f.extended) {
    return Reject::extended_frame;
  }
  if (f.remote) {
    return Reject::remote_frame;
  }
  if (f.dlc > Frame::kMaxDlc) {
    return Reject::wrong_dlc;
  }
  // A standard frame's identifier has 11 bits. The masks below would otherwise take the low
  // bits of a larger value (0x1081: EMCY of node 1) for a COB-ID of the mapping.
  if (f.id > Frame::kStandardIdMask) {
    return Reject::unknown_id;
  }

  const std::uint32_t id = f.id;
  if (id == kNmtId) {
    if (f.dlc != 2) {
      return Reject::wrong_dlc;
    }
    if (!known_nmt_command(f.data[0])) {
      return Reject::unknown_nmt_command;
    }
    Nmt m{static_cast<NmtCommand>(f.data[0]), std::nullopt};
    if (f.data[1] != 0) {
      m.node = NodeId::from(f.data[1]);
      if (!m.node) {
        return Reject::invalid_node_id;
      }
    }
    return Message{m};
  }
  if (id == kSyncId) {
    if (f.dlc > 1) {
      return Reject::wrong_dlc;
    }
    if (f.dlc == 1 && (f.data[0] == 0 || f.data[0] > kSyncCounterMax)) {
      return Reject::bad_sync_counter;
    }
    return Message{Sync{f.dlc == 1 ? f.data[0] : std::uint8_t{0}}};
  }

  // The node's function code is the upper 4 bits of the 11-bit COB-ID, its id the lower 7.
  const std::uint32_t function = id & 0x780;
  const std::uint32_t node = id & 0x07F;
  if (function != kEmcyBase && function != kTpdo1Base && function != kRpdo1Base &&
      function != kHeartbeatBase) {
    return Reject::unknown_id;
  }
  const auto nid = NodeId::from(node);
  if (!nid) {
    return Reject::invalid_node_id;
  }

  switch (function) {
    case kEmcyBase: {
      if (f.dlc != 8) {
        return Reject::wrong_dlc;
      }
      Emcy m{*nid, get_u16(f, 0), f.data[2], {}};
      for (std::size_t i = 0; i < m.manufacturer.size(); ++i) {
        m.manufacturer[i] = f.data[3 + i];
      }
      return Message{m};
    }
    case kTpdo1Base: {
      // 6 bytes, or 7 with the sample SYNC counter (0x2001).
      if (f.dlc == kPdo1Dlc + 1) {
        const std::uint8_t c = f.data[kPdo1Dlc];
        if (c == 0 || c > kSyncCounterMax) {
          return Reject::bad_sync_counter;
        }
        return Message{Tpdo1{*nid, get_u16(f, 0), get_i32(f, 2), c}};
      }
      if (auto r = check_pdo_length(f)) {
        return *r;
      }
      return Message{Tpdo1{*nid, get_u16(f, 0), get_i32(f, 2)}};
    }
    case kRpdo1Base: {
      if (auto r = check_pdo_length(f)) {
        return *r;
      }
      return Message{Rpdo1{*nid, get_u16(f, 0), get_i32(f, 2)}};
    }
    default: {  // heartbeat
      if (f.dlc != 1) {
        return Reject::wrong_dlc;
      }
      if (!known_nmt_state(f.data[0])) {
        return Reject::unknown_nmt_state;
      }
      return Message{Heartbeat{*nid, static_cast<NmtState>(f.data[0])}};
    }
  }
}

std::string_view to_string(Reject reason) noexcept {
  switch (reason) {
    case Reject::unknown_id:
      return "unknown id";
    case Reject::invalid_node_id:
      return "invalid node id";
    case Reject::wrong_dlc:
      return "wrong dlc";
    case Reject::truncated_pdo:
      return "truncated PDO";
    case Reject::unknown_nmt_command:
      return "unknown NMT command";
    case Reject::unknown_nmt_state:
      return "unknown NMT state";
    case Reject::extended_frame:
      return "extended frame";
    case Reject::remote_frame:
      return "remote frame";
    case Reject::error_frame:
      return "error frame";
    case Reject::bad_sync_counter:
      return "SYNC counter outside 1..240";
  }
  return "unknown reason";
}

DecodeResult Decoder::decode(const Frame& frame) noexcept {
  DecodeResult r = canopen::decode(frame);
  if (r) {
    ++accepted_;
  } else {
    ++rejected_[static_cast<std::size_t>(r.reason())];
  }
  return r;
}

std::uint64_t Decoder::rejected_total() const noexcept {
  std::uint64_t total = 0;
  for (auto n : rejected_) {
    total += n;
  }
  return total;
}

}  // namespace akfilc::can::canopen
