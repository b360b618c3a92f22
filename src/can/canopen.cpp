#include <utility>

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

namespace {

template <std::size_t I>
bool encode_if_held(const Message& m, Frame& f) noexcept {
  const auto* x = std::get_if<I>(&m);
  if (x != nullptr) {
    f = encode(*x);
  }
  return x != nullptr;
}

// Encodes the alternative that m holds. get_if rather than std::visit, which may throw
// bad_variant_access: a Message is never valueless (its alternatives cannot throw), so the
// default frame is never returned.
template <std::size_t... I>
Frame encode_alternative(const Message& m, std::index_sequence<I...> /*unused*/) noexcept {
  Frame f{};
  static_cast<void>((encode_if_held<I>(m, f) || ...));
  return f;
}

}  // namespace

Frame encode(const Message& m) noexcept {
  return encode_alternative(m, std::make_index_sequence<std::variant_size_v<Message>>{});
}

namespace {

// What no message of the mapping can be, whatever its COB-ID.
std::optional<Reject> check_format(const Frame& f) noexcept {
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
  // A standard frame's identifier has 11 bits. The masks of decode would otherwise take the low
  // bits of a larger value (0x1081: EMCY of node 1) for a COB-ID of the mapping.
  if (f.id > Frame::kStandardIdMask) {
    return Reject::unknown_id;
  }
  return std::nullopt;
}

DecodeResult decode_nmt(const Frame& f) noexcept {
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

bool valid_sync_counter(std::uint8_t c) noexcept {
  return c != 0 && c <= kSyncCounterMax;
}

DecodeResult decode_sync(const Frame& f) noexcept {
  if (f.dlc > 1) {
    return Reject::wrong_dlc;
  }
  if (f.dlc == 1 && !valid_sync_counter(f.data[0])) {
    return Reject::bad_sync_counter;
  }
  return Message{Sync{f.dlc == 1 ? f.data[0] : std::uint8_t{0}}};
}

DecodeResult decode_emcy(NodeId node, const Frame& f) noexcept {
  if (f.dlc != 8) {
    return Reject::wrong_dlc;
  }
  Emcy m{node, get_u16(f, 0), f.data[2], {}};
  for (std::size_t i = 0; i < m.manufacturer.size(); ++i) {
    m.manufacturer[i] = f.data[3 + i];
  }
  return Message{m};
}

DecodeResult decode_tpdo1(NodeId node, const Frame& f) noexcept {
  // 6 bytes, or 7 with the sample SYNC counter (0x2001).
  if (f.dlc == kPdo1Dlc + 1) {
    const std::uint8_t c = f.data[kPdo1Dlc];
    if (!valid_sync_counter(c)) {
      return Reject::bad_sync_counter;
    }
    return Message{Tpdo1{node, get_u16(f, 0), get_i32(f, 2), c}};
  }
  if (auto r = check_pdo_length(f)) {
    return *r;
  }
  return Message{Tpdo1{node, get_u16(f, 0), get_i32(f, 2)}};
}

DecodeResult decode_rpdo1(NodeId node, const Frame& f) noexcept {
  if (auto r = check_pdo_length(f)) {
    return *r;
  }
  return Message{Rpdo1{node, get_u16(f, 0), get_i32(f, 2)}};
}

DecodeResult decode_heartbeat(NodeId node, const Frame& f) noexcept {
  if (f.dlc != 1) {
    return Reject::wrong_dlc;
  }
  if (!known_nmt_state(f.data[0])) {
    return Reject::unknown_nmt_state;
  }
  return Message{Heartbeat{node, static_cast<NmtState>(f.data[0])}};
}

using NodeDecoder = DecodeResult (*)(NodeId, const Frame&) noexcept;

// The decoder of a node's message by the function code of its COB-ID; nullptr outside the
// mapping.
NodeDecoder node_decoder(std::uint32_t function) noexcept {
  switch (function) {
    case kEmcyBase:
      return decode_emcy;
    case kTpdo1Base:
      return decode_tpdo1;
    case kRpdo1Base:
      return decode_rpdo1;
    case kHeartbeatBase:
      return decode_heartbeat;
    case kSdoTxBase:
      return [](NodeId n, const Frame& f) noexcept { return detail::decode_sdo(n, false, f); };
    case kSdoRxBase:
      return [](NodeId n, const Frame& f) noexcept { return detail::decode_sdo(n, true, f); };
    default:
      return nullptr;
  }
}

}  // namespace

DecodeResult decode(const Frame& f) noexcept {
  if (auto r = check_format(f)) {
    return *r;
  }
  if (f.id == kNmtId) {
    return decode_nmt(f);
  }
  if (f.id == kSyncId) {
    return decode_sync(f);
  }
  // The node's function code is the upper 4 bits of the 11-bit COB-ID, its id the lower 7.
  const NodeDecoder decoder = node_decoder(f.id & 0x780);
  if (decoder == nullptr) {
    return Reject::unknown_id;
  }
  const auto node = NodeId::from(f.id & 0x07F);
  if (!node) {
    return Reject::invalid_node_id;
  }
  return decoder(*node, f);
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
    case Reject::sdo_unknown_command:
      return "unknown SDO command specifier";
    case Reject::sdo_block_transfer:
      return "SDO block transfer (not supported)";
    case Reject::sdo_bad_segment:
      return "SDO segment short of 7 bytes but not the last";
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
