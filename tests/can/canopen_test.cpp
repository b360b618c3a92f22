#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/can/canopen.hpp>

namespace akfilc::can::canopen {

// For readable failure messages of DecodeResult and Message comparisons.
void PrintTo(Reject r, std::ostream* os) {
  *os << to_string(r);
}

namespace {

std::string describe(const Message& m) {
  return to_string(encode(m));
}

TEST(NodeId, OnlyOneTo127) {
  EXPECT_FALSE(NodeId::from(0).has_value());
  EXPECT_FALSE(NodeId::from(128).has_value());
  EXPECT_FALSE(NodeId::from(255).has_value());
  EXPECT_FALSE(NodeId::from(1000).has_value());
  ASSERT_TRUE(NodeId::from(1).has_value());
  EXPECT_EQ(NodeId::from(127)->value(), 127);
  EXPECT_THROW(NodeId(0), std::out_of_range);
  EXPECT_THROW(NodeId(128), std::out_of_range);
  static_assert(NodeId(5).value() == 5);
}

// The wire format of each message, byte for byte, as a CANopen decoder reads it.
TEST(Encode, GoldenFrames) {
  EXPECT_EQ(encode(Nmt{NmtCommand::start, std::nullopt}), Frame::standard(0x000, {0x01, 0x00}));
  EXPECT_EQ(encode(Nmt{NmtCommand::reset_communication, NodeId(3)}),
            Frame::standard(0x000, {0x82, 0x03}));
  EXPECT_EQ(encode(Sync{}), Frame::standard(0x080));
  EXPECT_EQ(encode(Heartbeat{NodeId(0x10), NmtState::operational}), Frame::standard(0x710, {0x05}));
  EXPECT_EQ(encode(Heartbeat{NodeId(1), NmtState::pre_operational}),
            Frame::standard(0x701, {0x7F}));
  EXPECT_EQ(encode(Emcy{NodeId(2), 0x8130, 0x11, {1, 2, 3, 4, 5}}),
            Frame::standard(0x082, {0x30, 0x81, 0x11, 1, 2, 3, 4, 5}));
  EXPECT_EQ(encode(Rpdo1{NodeId(5), 0x000F, -2}),
            Frame::standard(0x205, {0x0F, 0x00, 0xFE, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(encode(Tpdo1{NodeId(3), 0x0637, 0x12345678}),
            Frame::standard(0x183, {0x37, 0x06, 0x78, 0x56, 0x34, 0x12}));
  EXPECT_EQ(encode(Tpdo1{NodeId(127), 0xFFFF, INT32_MIN}),
            Frame::standard(0x1FF, {0xFF, 0xFF, 0x00, 0x00, 0x00, 0x80}));
}

std::vector<Message> all_kinds_of_message() {
  std::vector<Message> m;
  for (auto c : {NmtCommand::start, NmtCommand::stop, NmtCommand::enter_pre_operational,
                 NmtCommand::reset_node, NmtCommand::reset_communication}) {
    m.emplace_back(Nmt{c, std::nullopt});
    m.emplace_back(Nmt{c, NodeId(1)});
    m.emplace_back(Nmt{c, NodeId(127)});
  }
  m.emplace_back(Sync{});
  m.emplace_back(Sync{1});
  m.emplace_back(Sync{240});
  m.emplace_back(Tpdo1{NodeId(9), 0x0637, -123, 17});
  for (auto s :
       {NmtState::boot_up, NmtState::stopped, NmtState::operational, NmtState::pre_operational}) {
    m.emplace_back(Heartbeat{NodeId(1), s});
    m.emplace_back(Heartbeat{NodeId(127), s});
  }
  m.emplace_back(Emcy{NodeId(1), 0, 0, {}});
  m.emplace_back(Emcy{NodeId(127), 0xFFFF, 0xFF, {0xFF, 0xFE, 0xFD, 0xFC, 0xFB}});
  for (std::int32_t v : {0, 1, -1, INT32_MAX, INT32_MIN, 123456}) {
    m.emplace_back(Rpdo1{NodeId(1), 0x000F, v});
    m.emplace_back(Tpdo1{NodeId(127), 0x0237, v});
  }
  m.emplace_back(Rpdo1{NodeId(64), 0xFFFF, 7});
  m.emplace_back(Tpdo1{NodeId(2), 0x0000, -7});
  return m;
}

TEST(Decode, EveryMessageRoundTrips) {
  for (const Message& m : all_kinds_of_message()) {
    const Frame f = encode(m);
    EXPECT_TRUE(f.valid()) << describe(m);
    EXPECT_FALSE(f.extended);
    const DecodeResult r = decode(f);
    ASSERT_TRUE(r.ok()) << describe(m) << ": " << to_string(r.reason());
    EXPECT_EQ(r.message(), m) << describe(m);
  }
}

TEST(Decode, TypedAccess) {
  const auto r = decode(encode(Tpdo1{NodeId(4), 0x0237, -5}));
  ASSERT_NE(r.get<Tpdo1>(), nullptr);
  EXPECT_EQ(r.get<Tpdo1>()->position, -5);
  EXPECT_EQ(r.get<Rpdo1>(), nullptr);
  EXPECT_EQ(decode(Frame::standard(0x580)).get<Tpdo1>(), nullptr);
}

Frame with_dlc(Frame f, std::uint8_t dlc) {
  f.dlc = dlc;
  return f;
}

std::vector<std::tuple<Frame, Reject>> malformed() {
  Frame ext = Frame::extended_id(0x181, {0, 0, 0, 0, 0, 0});
  Frame rtr = Frame::standard(0x701);
  rtr.remote = true;
  rtr.dlc = 1;
  Frame err;
  err.error = true;
  err.id = 0x40;
  err.dlc = 8;
  return {
      {Frame::standard(0x000, {0x01}), Reject::wrong_dlc},
      {Frame::standard(0x000, {0x01, 0x00, 0x00}), Reject::wrong_dlc},
      {Frame::standard(0x000, {0x03, 0x00}), Reject::unknown_nmt_command},
      {Frame::standard(0x000, {0x00, 0x00}), Reject::unknown_nmt_command},
      {Frame::standard(0x000, {0x01, 128}), Reject::invalid_node_id},
      {Frame::standard(0x000, {0x01, 200}), Reject::invalid_node_id},
      {Frame::standard(0x080, {0x00}), Reject::bad_sync_counter},
      {Frame::standard(0x080, {241}), Reject::bad_sync_counter},
      {Frame::standard(0x080, {1, 2}), Reject::wrong_dlc},
      {Frame::standard(0x181, {0, 0, 0, 0, 0, 0, 0}), Reject::bad_sync_counter},
      {Frame::standard(0x181, {0, 0, 0, 0, 0, 0, 250}), Reject::bad_sync_counter},
      {Frame::standard(0x180, {0, 0, 0, 0, 0, 0}), Reject::invalid_node_id},
      {Frame::standard(0x200, {0, 0, 0, 0, 0, 0}), Reject::invalid_node_id},
      {Frame::standard(0x700, {0x05}), Reject::invalid_node_id},
      {Frame::standard(0x181, {0, 0, 0, 0, 0}), Reject::truncated_pdo},
      {Frame::standard(0x181), Reject::truncated_pdo},
      {Frame::standard(0x201, {0x0F, 0x00}), Reject::truncated_pdo},
      {Frame::standard(0x201, {0, 0, 0, 0, 0, 0, 0}), Reject::wrong_dlc},
      {Frame::standard(0x181, {0, 0, 0, 0, 0, 0, 0, 0}), Reject::wrong_dlc},
      {Frame::standard(0x701, {0x05, 0x00}), Reject::wrong_dlc},
      {Frame::standard(0x701), Reject::wrong_dlc},
      {Frame::standard(0x701, {0x06}), Reject::unknown_nmt_state},
      {Frame::standard(0x701, {0x85}), Reject::unknown_nmt_state},  // node-guarding toggle bit
      {Frame::standard(0x081, {0, 0, 0, 0, 0, 0, 0}), Reject::wrong_dlc},
      {Frame::standard(0x281, {0, 0, 0, 0, 0, 0}), Reject::unknown_id},  // TPDO2
      {Frame::standard(0x301, {0, 0, 0, 0, 0, 0}), Reject::unknown_id},  // RPDO2
      {Frame::standard(0x100, {0, 0, 0, 0, 0, 0}), Reject::unknown_id},  // TIME
      {Frame::standard(0x7E5, {0x04}), Reject::unknown_id},              // LSS
      {ext, Reject::extended_frame},
      {rtr, Reject::remote_frame},
      {err, Reject::error_frame},
      {with_dlc(Frame::standard(0x181, {1, 2, 3, 4, 5, 6, 7, 8}), 15), Reject::wrong_dlc},
      // Standard ids have 11 bits: 0x1081 is not EMCY of node 1, nor 0x981 TPDO1 (tests/fuzz).
      {Frame::standard(0x1081, {0x10, 0x23, 1, 1, 2, 0x13, 4, 0x79}), Reject::unknown_id},
      {Frame::standard(0x981, {0x37, 0x02, 0, 0, 0, 0}), Reject::unknown_id},
      {Frame::standard(0xFFFF, {0x05}), Reject::unknown_id},
  };
}

TEST(Decode, MalformedFramesAreRejectedWithTheirReason) {
  for (const auto& [frame, reason] : malformed()) {
    const DecodeResult r = decode(frame);
    ASSERT_FALSE(r.ok()) << to_string(frame) << " decoded as " << describe(r.message());
    EXPECT_EQ(r.reason(), reason) << to_string(frame) << ": " << to_string(r.reason());
  }
}

TEST(Decoder, CountsRejectionsPerReason) {
  Decoder d;
  std::array<std::uint64_t, kRejectCount> expected{};
  const auto bad = malformed();
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& [frame, reason] : bad) {
      EXPECT_FALSE(d.decode(frame).ok());
      ++expected[static_cast<std::size_t>(reason)];
    }
  }
  const auto good = all_kinds_of_message();
  for (const Message& m : good) {
    EXPECT_TRUE(d.decode(encode(m)).ok());
  }
  for (std::size_t i = 0; i < kRejectCount; ++i) {
    EXPECT_EQ(d.rejected(static_cast<Reject>(i)), expected[i]) << to_string(static_cast<Reject>(i));
  }
  EXPECT_EQ(d.rejected_total(), 2 * bad.size());
  EXPECT_EQ(d.accepted(), good.size());
}

// Any frame at all: decoding never reads past dlc or crashes, and whatever it accepts encodes
// back to the very same frame (nothing in an accepted frame is ignored).
TEST(Decode, ArbitraryFramesAreSafeAndAcceptedOnesAreExact) {
  std::mt19937 rng(20240613);
  std::uniform_int_distribution<int> byte(0, 255);
  Decoder d;
  int accepted = 0;
  for (int i = 0; i < 200000; ++i) {
    Frame f;
    f.id = static_cast<std::uint32_t>(rng() % 0x800);
    f.dlc = static_cast<std::uint8_t>(rng() % 16);
    f.remote = rng() % 50 == 0;
    f.extended = rng() % 50 == 0;
    for (auto& b : f.data) {
      b = static_cast<std::uint8_t>(byte(rng));
    }
    // Bias towards the protocol's own ids and lengths, so acceptance is exercised too.
    if (i % 2 == 0) {
      static constexpr std::uint32_t bases[] = {0x000, 0x080, 0x180, 0x200, 0x700, 0x580, 0x600};
      f.id = bases[rng() % 7] + (f.id & 0x7F);
      f.dlc = static_cast<std::uint8_t>(rng() % 9);
      f.remote = f.extended = false;
    }
    const DecodeResult r = d.decode(f);
    if (r.ok()) {
      ++accepted;
      if (const auto* sdo = r.get<Sdo>()) {
        // CiA 301 leaves the bytes an SDO command does not use undefined (drives send anything
        // there): the decoder ignores them, encode writes 0, and the value survives the wire.
        EXPECT_EQ(f.data[0] >> 5, encode(r.message()).data[0] >> 5) << to_string(f);
        const DecodeResult again = decode(encode(r.message()));
        ASSERT_NE(again.get<Sdo>(), nullptr) << to_string(f);
        EXPECT_EQ(*again.get<Sdo>(), *sdo) << to_string(f);
      } else {
        EXPECT_EQ(encode(r.message()), f) << to_string(f);
      }
    }
  }
  EXPECT_GT(accepted, 1000);
  EXPECT_EQ(d.accepted() + d.rejected_total(), 200000U);
}

}  // namespace
}  // namespace akfilc::can::canopen
