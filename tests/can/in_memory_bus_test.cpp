#include <poll.h>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/can/in_memory_bus.hpp>

namespace akfilc::can {
namespace {

using namespace std::chrono_literals;

bool readable(int fd) {
  pollfd p{fd, POLLIN, 0};
  return ::poll(&p, 1, 0) == 1 && (p.revents & POLLIN);
}

Frame error_frame(std::uint32_t cls, std::uint8_t controller = 0, std::uint8_t tx = 0,
                  std::uint8_t rx = 0) {
  Frame e;
  e.error = true;
  e.id = cls;
  e.dlc = 8;
  e.data[1] = controller;
  e.data[6] = tx;
  e.data[7] = rx;
  return e;
}

TEST(InMemoryBus, EveryOtherEndpointSeesTheFrame) {
  InMemoryBus bus;
  auto a = bus.connect();
  auto b = bus.connect();
  auto c = bus.connect();
  const Frame sent = Frame::standard(0x181, {1, 2, 3, 4, 5, 6});
  const auto before = FrameClock::now();
  ASSERT_FALSE(a->send(sent));
  for (auto* ep : {b.get(), c.get()}) {
    Frame got;
    ASSERT_FALSE(ep->receive(got, 0ns));
    EXPECT_EQ(got, sent);
    ASSERT_TRUE(got.timestamp.has_value());
    EXPECT_GE(*got.timestamp, before);
    EXPECT_LE(*got.timestamp, FrameClock::now());
    EXPECT_EQ(ep->status().frames_received, 1U);
  }
  Frame own;
  EXPECT_EQ(a->receive(own, 0ns), std::errc::timed_out);  // no loopback, as on a real node
  EXPECT_EQ(a->status().frames_sent, 1U);
}

TEST(InMemoryBus, KeepsTheOrderOfEachSender) {
  InMemoryBus bus(1024);
  auto a = bus.connect();
  auto b = bus.connect();
  for (std::uint8_t i = 0; i < 200; ++i) {
    ASSERT_FALSE(a->send(Frame::standard(0x200, {i})));
  }
  for (std::uint8_t i = 0; i < 200; ++i) {
    Frame f;
    ASSERT_FALSE(b->receive(f, 0ns));
    EXPECT_EQ(f.data[0], i);
  }
}

TEST(InMemoryBus, ReceiveTimesOut) {
  InMemoryBus bus;
  auto a = bus.connect();
  Frame f;
  auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(a->receive(f, 0ns), std::errc::timed_out);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 200ms);  // loose: CI machines are busy
  t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(a->receive(f, 50ms), std::errc::timed_out);
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 50ms);
  EXPECT_LT(waited, 1s);
  EXPECT_FALSE(a->try_receive(1ms).has_value());
}

TEST(InMemoryBus, ReceiveWakesWhenAFrameArrives) {
  InMemoryBus bus;
  auto a = bus.connect();
  auto b = bus.connect();
  std::thread sender([&] {
    std::this_thread::sleep_for(30ms);
    a->send(Frame::standard(0x080));
  });
  const auto t0 = std::chrono::steady_clock::now();
  Frame f;
  const auto ec = b->receive(f, 5s);
  const auto waited = std::chrono::steady_clock::now() - t0;
  sender.join();
  ASSERT_FALSE(ec) << ec.message();
  EXPECT_EQ(f, Frame::standard(0x080));
  EXPECT_GE(waited, 25ms);
  EXPECT_LT(waited, 2s);
}

TEST(InMemoryBus, AFullQueueDropsAndCounts) {
  InMemoryBus bus(4);
  auto a = bus.connect();
  auto slow = bus.connect();
  for (std::uint8_t i = 0; i < 10; ++i) {
    ASSERT_FALSE(a->send(Frame::standard(0x181, {i})));
  }
  EXPECT_EQ(slow->status().rx_dropped, 6U);
  EXPECT_EQ(a->status().frames_sent, 10U);
  for (std::uint8_t i = 0; i < 4; ++i) {
    Frame f;
    ASSERT_FALSE(slow->receive(f, 0ns));
    EXPECT_EQ(f.data[0], i);  // the oldest are kept, as in a socket buffer
  }
  Frame f;
  EXPECT_EQ(slow->receive(f, 0ns), std::errc::timed_out);
  // Room again: delivery resumes.
  ASSERT_FALSE(a->send(Frame::standard(0x181, {99})));
  ASSERT_FALSE(slow->receive(f, 0ns));
  EXPECT_EQ(f.data[0], 99);
  EXPECT_EQ(slow->status().rx_dropped, 6U);
}

TEST(InMemoryBus, DescriptorIsReadableExactlyWhileFramesWait) {
  InMemoryBus bus;
  auto a = bus.connect();
  auto b = bus.connect();
  EXPECT_FALSE(readable(b->fd()));
  a->send(Frame::standard(0x181, {1}));
  a->send(Frame::standard(0x181, {2}));
  EXPECT_TRUE(readable(b->fd()));
  Frame f;
  ASSERT_FALSE(b->receive(f, 0ns));
  EXPECT_TRUE(readable(b->fd()));
  ASSERT_FALSE(b->receive(f, 0ns));
  EXPECT_FALSE(readable(b->fd()));
  EXPECT_FALSE(readable(a->fd()));
}

TEST(InMemoryBus, FiltersSelectIdentifiers) {
  InMemoryBus bus;
  auto a = bus.connect();
  InMemoryEndpointOptions o;
  o.filters = {Filter::exact(0x181), Filter{0x700, 0x780}};  // TPDO1 of node 1, all heartbeats
  auto b = bus.connect(o);
  for (std::uint32_t id : {0x181U, 0x182U, 0x701U, 0x77FU, 0x080U, 0x181U}) {
    a->send(Frame::standard(id, {1}));
  }
  a->send(Frame::extended_id(0x181, {1}));  // same number, other format: not accepted
  std::vector<std::uint32_t> got;
  Frame f;
  while (!b->receive(f, 0ns)) {
    got.push_back(f.id);
  }
  EXPECT_EQ(got, (std::vector<std::uint32_t>{0x181, 0x701, 0x77F, 0x181}));
}

TEST(InMemoryBus, RejectsInvalidFrames) {
  InMemoryBus bus;
  auto a = bus.connect();
  auto b = bus.connect();
  EXPECT_EQ(a->send(Frame::standard(0x800)), std::errc::invalid_argument);
  Frame f = Frame::standard(0x100);
  f.dlc = 9;
  EXPECT_EQ(a->send(f), std::errc::invalid_argument);
  EXPECT_EQ(a->status().send_failures, 2U);
  EXPECT_EQ(a->status().frames_sent, 0U);
  EXPECT_EQ(b->receive(f, 0ns), std::errc::timed_out);
}

TEST(InMemoryBus, ErrorFramesBecomeBusState) {
  InMemoryBus bus;
  auto controller = bus.connect();
  auto node = bus.connect();
  InMemoryEndpointOptions o;
  o.deliver_error_frames = true;
  auto monitor = bus.connect(o);

  EXPECT_EQ(node->status().state, BusState::error_active);
  controller->send(error_frame(error_class::kController | error_class::kCounters,
                               controller_error::kTxWarning, 100, 3));
  EXPECT_EQ(node->status().state, BusState::error_warning);
  EXPECT_EQ(node->status().tx_error_counter, 100);
  EXPECT_EQ(node->status().rx_error_counter, 3);
  controller->send(error_frame(error_class::kController | error_class::kCounters,
                               controller_error::kRxPassive | controller_error::kRxOverflow, 100,
                               130));
  EXPECT_EQ(node->status().state, BusState::error_passive);
  EXPECT_EQ(node->status().rx_overruns, 1U);
  controller->send(error_frame(error_class::kBusOff));
  EXPECT_EQ(node->status().state, BusState::bus_off);
  EXPECT_EQ(node->status().bus_off_events, 1U);
  controller->send(error_frame(error_class::kRestarted));
  EXPECT_EQ(node->status().state, BusState::error_active);
  controller->send(error_frame(error_class::kAck | error_class::kProtocol));
  controller->send(error_frame(error_class::kController, controller_error::kActive));
  const BusStatus s = node->status();
  EXPECT_EQ(s.state, BusState::error_active);
  EXPECT_EQ(s.error_frames, 6U);
  EXPECT_EQ(s.bus_errors, 1U);
  EXPECT_EQ(s.frames_received, 0U);

  Frame f;
  EXPECT_EQ(node->receive(f, 0ns), std::errc::timed_out);  // not handed to a protocol
  int delivered = 0;
  while (!monitor->receive(f, 0ns)) {
    EXPECT_TRUE(f.error);
    ++delivered;
  }
  EXPECT_EQ(delivered, 6);
}

TEST(InMemoryBus, LimitsTheNumberOfEndpoints) {
  InMemoryBus bus;
  std::vector<std::unique_ptr<InMemoryEndpoint>> eps;
  for (std::size_t i = 0; i < InMemoryBus::kMaxEndpoints; ++i) {
    eps.push_back(bus.connect());
  }
  EXPECT_THROW(bus.connect(), std::length_error);
  eps.pop_back();  // a slot frees when an endpoint goes
  EXPECT_NO_THROW(eps.push_back(bus.connect()));
}

TEST(InMemoryBus, EndpointsOutliveTheBusObject) {
  std::unique_ptr<InMemoryEndpoint> a;
  std::unique_ptr<InMemoryEndpoint> b;
  {
    InMemoryBus bus;
    a = bus.connect();
    b = bus.connect();
  }
  ASSERT_FALSE(a->send(Frame::standard(0x181)));
  EXPECT_TRUE(b->try_receive(0ns).has_value());
}

// Two threads send at once: nothing is lost, each sender's order holds, and every receiver sees
// one and the same interleaving, as nodes on one wire do.
TEST(InMemoryBus, ConcurrentSendersGiveOneOrderToAllReceivers) {
  constexpr std::size_t kPerSender = 20000;
  InMemoryBus bus(1 << 16);
  auto s1 = bus.connect();
  auto s2 = bus.connect();
  auto r1 = bus.connect();
  auto r2 = bus.connect();
  auto send_all = [](InMemoryEndpoint& ep, std::uint32_t id) {
    for (std::size_t i = 0; i < kPerSender; ++i) {
      Frame f = Frame::standard(id, {0, 0, 0, 0});
      for (int k = 0; k < 4; ++k) {
        f.data[static_cast<std::size_t>(k)] = (i >> (8 * k)) & 0xFF;
      }
      EXPECT_FALSE(ep.send(f));
    }
  };
  std::vector<Frame> got1;
  std::vector<Frame> got2;
  auto receive_all = [](InMemoryEndpoint& ep, std::vector<Frame>& out) {
    out.reserve(2 * kPerSender);
    Frame f;
    while (out.size() < 2 * kPerSender && !ep.receive(f, 5s)) {
      out.push_back(f);
    }
  };
  std::thread t1(send_all, std::ref(*s1), 0x101);
  std::thread t2(send_all, std::ref(*s2), 0x102);
  std::thread t3(receive_all, std::ref(*r1), std::ref(got1));
  std::thread t4(receive_all, std::ref(*r2), std::ref(got2));
  t1.join();
  t2.join();
  t3.join();
  t4.join();
  ASSERT_EQ(got1.size(), 2U * kPerSender);
  ASSERT_EQ(got2.size(), 2U * kPerSender);
  EXPECT_EQ(r1->status().rx_dropped, 0U);
  EXPECT_TRUE(got1 == got2) << "receivers saw different interleavings";
  int next[2] = {0, 0};
  for (const Frame& f : got1) {
    const int i = f.data[0] | (f.data[1] << 8) | (f.data[2] << 16) | (f.data[3] << 24);
    int& expected = next[f.id - 0x101];
    ASSERT_EQ(i, expected) << "sender " << std::hex << f.id << " reordered";
    ++expected;
  }
}

}  // namespace
}  // namespace akfilc::can
