// libFuzzer target: the CANopen codec and what the controller does with frames from the bus.
//
// Input: one setup byte, then frame records until the bytes run out:
//
//   setup    bit 0: the master's endpoint gets error frames delivered (else they only change
//                   its bus state); bit 1: bring the master up first (drive faults and boot-ups
//                   count only once it is running); bits 2-3: axes - 1 (nodes 1, 2, 127, 64)
//   record   flags u8   bit 0 extended, bit 1 remote, bit 2 error, bits 3-7 a master action
//                       run after the frame was put on the bus (see act() below)
//            id    u16  little-endian, all 16 bits: standard ids above 0x7FF are tried too
//            dlc   u8   all 256 values; min(dlc, 8) data bytes follow
//
// Every frame goes to every decoder of the codec (canopen::decode, a counting Decoder, the
// CiA 402 statusword/controlword decoding of what it carries, parse_frame of its candump text),
// and onto an in-memory bus whose other endpoint a drive::CanMaster polls, so the master's
// state handling sees the same frames a real bus would bring (the bus, like the kernel, refuses
// frames that are not valid()). The input bytes themselves are also parsed as candump text.
//
// Invariants (abort() on violation, after printing what broke):
// - an accepted frame encodes back to the same frame on the wire (an SDO frame: to its canonical
//   form, unused bits zero) and decodes again to the same message; accepted values are in their
//   ranges (node 1..127, SYNC counters 0 or 1..240);
// - a rejected frame carries a known reason, and the flag reasons come first (error, extended,
//   remote);
// - the master's SDO requests (commissioning at bring-up, again after a node's boot-up) go to
//   its own nodes; a simulated drive's SDO server answers them, so bring-up completes;
// - the Decoder counts every frame exactly once, under the reason decode() gave;
// - a statusword's CiA 402 state encodes back to the same bits; a drive state machine fed the
//   controlwords stays in a state its own statusword reports;
// - parse_frame(to_string(f)) == f for every valid frame, and whatever parse_frame accepts is
//   valid();
// - the master: rejects what the decoder rejects, sends only valid frames of the protocol (RPDO1
//   to its own nodes, SYNC with the CiA 301 counter 1..240 counting up cyclically, NMT), reports
//   faults with an axis in range and an EMCY code for EMCY, and keeps feedback consistent
//   (position = counts * position_step, the TPDO1 count never decreasing).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <akfilc/can/canopen.hpp>
#include <akfilc/can/cia402.hpp>
#include <akfilc/can/frame.hpp>
#include <akfilc/can/in_memory_bus.hpp>
#include <akfilc/drive/can_master.hpp>
#include <akfilc/simulation/drive_sim_od.hpp>

namespace {

namespace can = akfilc::can;
namespace co = akfilc::can::canopen;
namespace ds = akfilc::can::cia402;
namespace drive = akfilc::drive;

constexpr unsigned kNodes[] = {1, 2, 127, 64};
constexpr double kPositionStep = 1e-6;

[[noreturn]] void violated(const char* what, const can::Frame* f = nullptr) {
  std::fprintf(stderr, "fuzz_canopen: invariant violated: %s%s%s\n", what, f ? ": frame " : "",
               f ? can::to_string(*f).c_str() : "");
  std::abort();
}

void check(bool ok, const char* what, const can::Frame* f = nullptr) {
  if (!ok) violated(what, f);
}

// The reason decode() must give for the flags, which it checks before anything else.
bool flag_reason_consistent(const can::Frame& f, co::Reject r) {
  if (f.error) return r == co::Reject::error_frame;
  if (f.extended) return r == co::Reject::extended_frame;
  if (f.remote) return r == co::Reject::remote_frame;
  return r != co::Reject::error_frame && r != co::Reject::extended_frame &&
         r != co::Reject::remote_frame;
}

void check_message_ranges(const co::DecodeResult& r, const can::Frame& f) {
  const co::Message& m = r.message();
  if (const auto* s = std::get_if<co::Sync>(&m)) {
    check(s->counter <= co::kSyncCounterMax, "SYNC counter above 240 accepted", &f);
  }
  if (const auto* t = std::get_if<co::Tpdo1>(&m)) {
    check(t->sync_counter <= co::kSyncCounterMax, "TPDO1 counter above 240 accepted", &f);
    check(co::NodeId::is_valid(t->node.value()), "TPDO1 node out of range", &f);
  }
  if (const auto* q = std::get_if<co::Sdo>(&m)) {
    check(co::NodeId::is_valid(q->node), "SDO node out of range", &f);
  }
  if (const auto* n = std::get_if<co::Nmt>(&m)) {
    check(!n->node || co::NodeId::is_valid(n->node->value()), "NMT node out of range", &f);
  }
  // Typed access agrees with the variant.
  const int typed = (r.get<co::Nmt>() != nullptr) + (r.get<co::Sync>() != nullptr) +
                    (r.get<co::Heartbeat>() != nullptr) + (r.get<co::Emcy>() != nullptr) +
                    (r.get<co::Rpdo1>() != nullptr) + (r.get<co::Tpdo1>() != nullptr) +
                    (r.get<co::Sdo>() != nullptr);
  check(typed == 1, "DecodeResult::get<T> does not find exactly one type", &f);
}

void check_cia402(std::uint16_t statusword) {
  if (const auto st = ds::state_from_statusword(statusword)) {
    // The states whose bit 5 is undefined are told by 0x004F, the others by 0x006F.
    const bool without_bit5 = *st == ds::State::not_ready_to_switch_on ||
                              *st == ds::State::switch_on_disabled ||
                              *st == ds::State::fault_reaction_active || *st == ds::State::fault;
    const std::uint16_t mask =
        without_bit5 ? ds::sw::kMaskWithoutQuickStop : ds::sw::kMaskWithQuickStop;
    const std::uint16_t bits = ds::statusword_bits(*st);
    check(ds::state_from_statusword(bits) == st, "statusword_bits does not decode to its state");
    check((statusword & mask) == bits, "statusword decodes to a state with other bits");
  }
  ds::DriveMaster dm;
  const std::uint16_t cw =
      dm.toward_operation_enabled(statusword, ds::DriveMaster::FaultPolicy::reset);
  check(cw == ds::cw::kDisableVoltage || cw == ds::cw::kShutdown ||
            cw == ds::cw::kSwitchOnCommand || cw == ds::cw::kEnableOperationCommand ||
            cw == ds::cw::kFaultResetCommand,
        "DriveMaster chose a controlword outside its command set");
  check(dm.last_controlword() == cw, "DriveMaster does not remember its controlword");
}

void check_text_round_trip(const can::Frame& f) {
  if (!f.valid()) return;
  // An error frame's text has no room for the extended flag (candump shows CAN_ERR_FLAG in the
  // 8-digit id either way), so only the flag combinations the text can tell apart are compared.
  if (f.error && f.extended) return;
  const std::string text = can::to_string(f);
  const auto back = can::parse_frame(text);
  check(back.has_value(), "parse_frame refuses what to_string wrote", &f);
  check(*back == f, "parse_frame(to_string(f)) != f", &f);
}

void check_parsed_text(std::string_view text) {
  const auto f = can::parse_frame(text);
  if (!f) return;
  check(f->valid(), "parse_frame accepted an invalid frame", &*f);
  check_text_round_trip(*f);
}

// ---- the master on an in-memory bus ----------------------------------------------------------

class MasterHarness {
 public:
  explicit MasterHarness(std::uint8_t setup)
      : deliver_errors_((setup & 1) != 0),
        bus_(256),
        master_ep_(bus_.connect({{}, deliver_errors_})),
        wire_(bus_.connect({{}, true})),
        master_(*master_ep_, config((setup >> 2) & 3)) {
    for (std::size_t j = 0; j < master_.axes(); ++j) {
      nodes_.push_back(
          {drive::make_drive_dictionary(kNodes[j], {}, 0.1), drive::SdoServer(kNodes[j], {})});
    }
  }

  static drive::MasterConfig config(unsigned extra_axes) {
    drive::MasterConfig c;
    for (unsigned j = 0; j <= extra_axes; ++j) {
      drive::MasterAxisConfig a;
      a.name = "A" + std::to_string(j);
      a.node = kNodes[j];
      a.position_step = kPositionStep;
      a.command_step = 1e-5;
      c.axes.push_back(a);
    }
    c.heartbeat_timeout = 0.25;
    return c;
  }

  // Commissions every node (drain() answers the SDO requests), then puts every axis in
  // Operation enabled (TPDO1 with statusword 0x0027 on the bus), so the master is running.
  void bring_up() {
    master_.begin_bring_up(now_, 10.0);
    bool enabled_sent = false;
    for (int step = 0; step < 10000; ++step) {
      poll();
      const drive::CanMaster::BringUp r = master_.bring_up_step(now_);
      drain();
      if (r == drive::CanMaster::BringUp::done) return;
      check(r == drive::CanMaster::BringUp::pending, "bring_up failed with every node answering");
      bool commissioned = true;
      for (std::size_t j = 0; j < master_.axes(); ++j) {
        commissioned =
            commissioned && master_.commissioning(j).status() == drive::Commissioning::Status::done;
      }
      if (commissioned && !enabled_sent) {
        for (std::size_t j = 0; j < master_.axes(); ++j) {
          put(co::encode(co::Tpdo1{co::NodeId(kNodes[j]), 0x0027, 0}));
        }
        enabled_sent = true;
      }
    }
    violated("bring_up did not finish with every node answering");
  }

  void put(const can::Frame& f) {
    const std::error_code ec = wire_->send(f);
    check(!ec == f.valid(), "the in-memory bus disagrees with Frame::valid()", &f);
    if (ec) return;
    if (!f.error) ++expected_frames_;
    if (f.error && deliver_errors_) ++expected_error_frames_;
    // What the master's decoder will see: data frames, and error frames where delivered.
    if ((!f.error || deliver_errors_) && !co::decode(f).ok()) ++expected_rejected_;
  }

  void act(unsigned op, const can::Frame& f) {
    switch (op) {
      case 0:
      case 1:
      case 2:
      case 3:
        break;  // most records only add a frame
      case 4:
      case 5:
      case 6:
      case 7:
        poll();
        break;
      case 8:
        master_.send_sync();
        break;
      case 9: {
        double u[drive::kMaxAxes] = {};
        std::memcpy(&u[0], f.data.data(), sizeof(double));  // NaN, inf, huge: all clamped
        for (std::size_t j = 1; j < drive::kMaxAxes; ++j) {
          u[j] = static_cast<double>(static_cast<std::int8_t>(f.data[j])) * 1e3;
        }
        master_.send_commands(u);
        break;
      }
      case 10:
        master_.take_feedback();
        for (std::size_t j = 0; j < master_.axes(); ++j) {
          check(!master_.feedback(j).fresh, "take_feedback left feedback fresh");
        }
        check(!master_.all_fresh(), "all_fresh after take_feedback");
        break;
      case 11:
        master_.check_heartbeats(now_);
        break;
      case 12:
        master_.quick_stop();
        break;
      case 13:
        master_.disable();
        break;
      case 14:
        master_.fault_reset();
        break;
      case 15:
        master_.clear_fault();
        break;
      case 16:
        master_.home(now_);
        break;
      case 17:
        now_ += static_cast<double>(f.data[0]) * 0.01;  // up to 2.55 s: heartbeats go stale
        break;
      default:
        poll();
        master_.send_sync();
        break;
    }
    drain();
    check_master();
  }

  void poll() {
    now_ += 0.001;
    master_.poll(now_);
  }

  // What the master sent: valid frames of the protocol, to its own nodes; its SDO requests are
  // answered by the node's server.
  void drain() {
    can::Frame f;
    while (!wire_->receive(f, std::chrono::nanoseconds(0))) {
      check(f.valid(), "the master sent an invalid frame", &f);
      const co::DecodeResult r = co::decode(f);
      check(r.ok(), "the master sent a frame the codec rejects", &f);
      if (const auto* s = r.get<co::Sync>()) {
        check(s->counter >= 1 && s->counter <= co::kSyncCounterMax,
              "the master's SYNC carries no CiA 301 counter (1..240)", &f);
        if (last_sync_ != 0) {
          const unsigned next = last_sync_ == co::kSyncCounterMax ? 1U : last_sync_ + 1U;
          check(s->counter == next, "the master's SYNC counter does not count up cyclically", &f);
        }
        last_sync_ = s->counter;
      } else if (const auto* p = r.get<co::Rpdo1>()) {
        bool own = false;
        for (std::size_t j = 0; j < master_.axes(); ++j) own = own || kNodes[j] == p->node.value();
        check(own, "the master sent RPDO1 to a node it does not drive", &f);
      } else if (const auto* q = r.get<co::Sdo>()) {
        check(q->to_server, "the master sent an SDO response", &f);
        answer(*q, f);
      } else {
        check(r.get<co::Nmt>() != nullptr,
              "the master sent something other than RPDO1/SYNC/NMT/SDO", &f);
      }
    }
  }

  void answer(const co::Sdo& q, const can::Frame& f) {
    for (std::size_t j = 0; j < master_.axes(); ++j) {
      if (kNodes[j] != q.node) continue;
      std::uint32_t written = 0;
      if (const auto reply = nodes_[j].server.on_request(q, nodes_[j].od, written)) put(*reply);
      return;
    }
    violated("the master sent an SDO request to a node it does not drive", &f);
  }

  void check_master() {
    check(master_ep_->status().send_failures == 0, "the master's sends failed");
    const drive::FaultReport& fr = master_.fault();
    if (master_.faulted()) {
      check(fr.axis >= -1 && fr.axis < static_cast<int>(master_.axes()), "fault axis out of range");
      // Bus faults (bus-off, error passive: the controller's state) are nobody's; node faults
      // name the axis.
      const bool bus_fault =
          fr.fault == drive::MasterFault::bus_off || fr.fault == drive::MasterFault::error_passive;
      check(!bus_fault || fr.axis == -1, "a bus fault names an axis");
      check(bus_fault || fr.axis >= 0, "node fault names no axis");
      check(fr.fault != drive::MasterFault::emcy || fr.emcy_code != 0, "EMCY fault without code");
      check(to_string(fr.fault) != "?", "fault without a name");
    } else {
      check(fr.axis == -1 && fr.emcy_code == 0, "no fault, but a fault report");
    }
    for (std::size_t j = 0; j < master_.axes(); ++j) {
      const drive::AxisFeedback& fb = master_.feedback(j);
      check(fb.position == static_cast<double>(fb.counts) * kPositionStep,
            "feedback position is not counts * position_step");
      check(fb.received >= received_[j], "the TPDO1 count went down");
      check(!fb.fresh || fb.received > 0, "fresh feedback without a TPDO1");
      received_[j] = fb.received;
    }
  }

  void finish() {
    poll();
    drain();
    check_master();
    // Every frame put on the bus reached the master's endpoint or was dropped there (its ring
    // holds 256 frames); when none was dropped, the master decoded each one exactly once and
    // rejected exactly those the codec rejects. frames_received counts data frames only, while
    // rx_dropped counts a dropped error frame too (where they are delivered), so with drops the
    // sum lies between the data frames and the data plus error frames put on the bus.
    const can::BusStatus st = master_ep_->status();
    check(st.frames_received + st.rx_dropped >= expected_frames_ &&
              st.frames_received + st.rx_dropped <= expected_frames_ + expected_error_frames_,
          "the master's endpoint lost count of frames");
    if (st.rx_dropped == 0) {
      check(st.frames_received == expected_frames_, "the master's endpoint lost a data frame");
      check(master_.rejected_frames() == expected_rejected_,
            "the master rejected other frames than the codec");
    }
  }

 private:
  bool deliver_errors_;
  can::InMemoryBus bus_;
  std::unique_ptr<can::InMemoryEndpoint> master_ep_;
  std::unique_ptr<can::InMemoryEndpoint> wire_;
  drive::CanMaster master_;
  struct Node {
    drive::ObjectDictionary od;
    drive::SdoServer server;
  };
  std::vector<Node> nodes_;  ///< the simulated drives' SDO side, one per axis
  double now_ = 1000.0;
  unsigned last_sync_ = 0;
  std::uint64_t expected_frames_ = 0;
  std::uint64_t expected_error_frames_ = 0;  ///< error frames queued for the master (or dropped)
  std::uint64_t expected_rejected_ = 0;
  std::uint64_t received_[drive::kMaxAxes] = {};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check_parsed_text(std::string_view(reinterpret_cast<const char*>(data), size));
  if (size < 1) return 0;
  const std::uint8_t setup = data[0];
  MasterHarness h(setup);
  if (setup & 2) h.bring_up();

  co::Decoder counting;
  std::uint64_t frames = 0;
  std::size_t at = 1;
  while (size - at >= 4) {
    const std::uint8_t flags = data[at];
    can::Frame f;
    f.extended = (flags & 1) != 0;
    f.remote = (flags & 2) != 0;
    f.error = (flags & 4) != 0;
    f.id = static_cast<std::uint32_t>(data[at + 1] | (data[at + 2] << 8));
    f.dlc = data[at + 3];
    at += 4;
    const std::size_t n = std::min({std::size_t{f.dlc}, can::Frame::kMaxDlc, size - at});
    std::memcpy(f.data.data(), data + at, n);
    at += n;

    // Stateless and counting decoders agree, and decoding is deterministic.
    const co::DecodeResult r = co::decode(f);
    const std::uint64_t before = counting.rejected_total() + counting.accepted();
    const co::DecodeResult r2 = counting.decode(f);
    ++frames;
    check(counting.rejected_total() + counting.accepted() == before + 1,
          "the Decoder did not count the frame exactly once", &f);
    check(counting.accepted() + counting.rejected_total() == frames, "Decoder totals drifted", &f);
    check(r.ok() == r2.ok(), "decode is not deterministic", &f);

    if (r.ok()) {
      check(r2.message() == r.message(), "decode is not deterministic", &f);
      check(f.valid(), "decode accepted a frame that is not valid()", &f);
      check_message_ranges(r, f);
      const can::Frame again = co::encode(r.message());
      // An SDO frame's unused bits and bytes (CiA 301: "not used", "reserved") are ignored on
      // receipt, so only its meaning must survive: encode gives the canonical frame (zeros).
      check(again == f || r.get<co::Sdo>() != nullptr,
            "an accepted frame does not encode back to itself", &f);
      const co::DecodeResult r3 = co::decode(again);
      check(r3.ok() && r3.message() == r.message(), "encode(decode(f)) decodes differently", &f);
      if (const auto* t = r.get<co::Tpdo1>()) check_cia402(t->statusword);
      if (const auto* p = r.get<co::Rpdo1>()) {
        ds::DriveStateMachine sm;
        sm.initialisation_complete();
        for (int k = 0; k < 4; ++k) {
          const ds::Command c = sm.on_controlword(p->controlword);
          check(ds::to_string(c) != "unknown", "controlword decoded to no command", &f);
          check(ds::state_from_statusword(sm.statusword()) == sm.state(),
                "the drive's statusword does not show its state", &f);
          if (sm.state() == ds::State::quick_stop_active) sm.quick_stop_complete();
        }
        sm.fault_detected();
        sm.fault_reaction_complete();
        check(sm.state() == ds::State::fault, "fault reaction did not end in Fault", &f);
        sm.on_controlword(0);
        sm.on_controlword(ds::cw::kFaultResetCommand);
        check(sm.state() == ds::State::switch_on_disabled, "fault reset did not leave Fault", &f);
      }
    } else {
      const co::Reject why = r.reason();
      check(static_cast<std::size_t>(why) < co::kRejectCount, "reject reason out of range", &f);
      check(r2.reason() == why, "decode is not deterministic", &f);
      check(co::to_string(why) != "unknown reason", "reject reason without a name", &f);
      check(flag_reason_consistent(f, why), "reject reason ignores the frame's flags", &f);
      check(counting.rejected(why) > 0, "the Decoder did not count the reason", &f);
    }
    check_text_round_trip(f);

    h.put(f);
    h.act(flags >> 3, f);
  }
  h.finish();
  return 0;
}
