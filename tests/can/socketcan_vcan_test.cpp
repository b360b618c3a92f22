// SocketCanBus on a real kernel vcan (label vcan: run through tools/vcan-vm, which provides
// vcan0 and vcan1 on the host or in a VM). These tests fail, rather than skip, without vcan0:
// a VM that came up without it must not pass as green.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <poll.h>
#include <string>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/can/canopen.hpp>
#include <akfilc/can/socketcan_bus.hpp>

namespace akfilc::can {
namespace {

using namespace std::chrono_literals;
namespace co = canopen;

class Vcan : public testing::Test {
 protected:
  void SetUp() override {
    for (const char* i : {"vcan0", "vcan1"}) {
      ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + i))
          << i << " is missing: run the vcan tests through tools/vcan-vm";
    }
  }
  static SocketCanBus open(const std::string& name = "vcan0", std::vector<Filter> filters = {}) {
    SocketCanOptions o;
    o.interface = name;
    o.filters = std::move(filters);
    return SocketCanBus(o);
  }
  // Everything that arrives within `quiet` of the previous frame.
  static std::vector<Frame> drain(Bus& bus, std::chrono::milliseconds quiet = 100ms) {
    std::vector<Frame> got;
    Frame f;
    while (!bus.receive(f, quiet)) {
      got.push_back(f);
    }
    return got;
  }
};

// A candump-like plain CAN_RAW socket, to check the frames on the wire without our code.
class RawSocket {
 public:
  explicit RawSocket(const char* name) : fd_(::socket(PF_CAN, SOCK_RAW, CAN_RAW)) {
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(::if_nametoindex(name));
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~RawSocket() { ::close(fd_); }
  RawSocket(const RawSocket&) = delete;
  RawSocket& operator=(const RawSocket&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }
  bool read(can_frame& cf, int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, timeout_ms) == 1 && ::read(fd_, &cf, sizeof cf) == sizeof cf;
  }
  bool write(const can_frame& cf) { return ::write(fd_, &cf, sizeof cf) == sizeof cf; }

 private:
  int fd_;
  bool ok_ = false;
};

std::string run(const std::string& command) {
  std::string out;
  FILE* p = ::popen(command.c_str(), "r");
  if (p == nullptr) {
    return out;
  }
  char buf[512];
  while (std::fgets(buf, sizeof buf, p) != nullptr) {
    out += buf;
  }
  ::pclose(p);
  return out;
}

TEST_F(Vcan, RoundTripBetweenTwoSockets) {
  auto a = open();
  auto b = open();
  Frame remote = Frame::standard(0x701);
  remote.remote = true;
  remote.dlc = 1;
  const std::vector<Frame> sent = {
      Frame::standard(0x181, {1, 2, 3, 4, 5, 6}), Frame::standard(0x080),
      Frame::standard(0x7FF, {0xFF, 0xFE, 0xFD, 0xFC, 0xFB, 0xFA, 0xF9, 0xF8}),
      Frame::extended_id(0x1ABCDEF0 & Frame::kExtendedIdMask, {9}), remote};
  for (const Frame& f : sent) {
    ASSERT_FALSE(a.send(f)) << f;
  }
  const auto got = drain(b);
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(got[i], sent[i]);
  }
  EXPECT_EQ(a.status().frames_sent, sent.size());
  EXPECT_EQ(b.status().frames_received, sent.size());
  Frame own;
  EXPECT_EQ(a.receive(own, 50ms), std::errc::timed_out) << "own frames must not loop back";
}

TEST_F(Vcan, KernelTimestampsArePresent) {
  auto a = open();
  auto b = open();
  const auto before = FrameClock::now();
  ASSERT_FALSE(a.send(Frame::standard(0x123, {1})));
  Frame f;
  ASSERT_FALSE(b.receive(f, 1s));
  const auto after = FrameClock::now();
  ASSERT_TRUE(f.timestamp.has_value()) << f;
  EXPECT_GE(*f.timestamp, before - 1ms);
  EXPECT_LE(*f.timestamp, after + 1ms);
}

TEST_F(Vcan, ReceiveFilterPassesOnlyTheConfiguredIds) {
  auto a = open();
  auto tpdo_and_heartbeats = open("vcan0", {Filter::exact(0x181), Filter{0x700, 0x780}});
  for (std::uint32_t id : {0x181U, 0x182U, 0x701U, 0x77FU, 0x080U, 0x201U, 0x181U}) {
    ASSERT_FALSE(a.send(Frame::standard(id, {0})));
  }
  ASSERT_FALSE(a.send(Frame::extended_id(0x181, {0})));
  std::vector<std::uint32_t> ids;
  for (const Frame& f : drain(tpdo_and_heartbeats)) {
    ids.push_back(f.id);
  }
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x181, 0x701, 0x77F, 0x181}));
}

TEST_F(Vcan, InterfacesAreSeparateBuses) {
  auto a0 = open("vcan0");
  auto b1 = open("vcan1");
  auto a1 = open("vcan1");
  ASSERT_FALSE(a0.send(Frame::standard(0x100, {0})));
  ASSERT_FALSE(a1.send(Frame::standard(0x101, {1})));
  const auto got = drain(b1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0], Frame::standard(0x101, {1}));
}

TEST_F(Vcan, FramesOfAPlainRawSocketParse) {
  RawSocket raw("vcan0");
  ASSERT_TRUE(raw.ok()) << std::strerror(errno);
  auto bus = open();
  // Our frame, as a candump-like socket reads it, is the CANopen message we encoded.
  const co::Rpdo1 cmd{co::NodeId(5), 0x000F, -123456};
  ASSERT_FALSE(bus.send(co::encode(cmd)));
  can_frame cf{};
  ASSERT_TRUE(raw.read(cf, 1000));
  EXPECT_EQ(cf.can_id, 0x205U);
  ASSERT_EQ(cf.len, 6);
  Frame seen = Frame::standard(cf.can_id & CAN_SFF_MASK);
  seen.dlc = cf.len;
  std::copy_n(cf.data, 8, seen.data.begin());
  const auto decoded = co::decode(seen);
  ASSERT_NE(decoded.get<co::Rpdo1>(), nullptr) << seen;
  EXPECT_EQ(*decoded.get<co::Rpdo1>(), cmd);

  // And a frame another program writes decodes through our socket.
  can_frame tpdo{};
  tpdo.can_id = 0x185;
  tpdo.len = 6;
  const std::uint8_t bytes[] = {0x37, 0x02, 0x40, 0xE2, 0x01, 0x00};
  std::memcpy(tpdo.data, bytes, sizeof bytes);
  ASSERT_TRUE(raw.write(tpdo));
  Frame f;
  ASSERT_FALSE(bus.receive(f, 1s));
  const auto d = co::decode(f);
  ASSERT_NE(d.get<co::Tpdo1>(), nullptr) << f;
  EXPECT_EQ(*d.get<co::Tpdo1>(), (co::Tpdo1{co::NodeId(5), 0x0237, 123456}));
}

TEST_F(Vcan, CandumpLogOfOurFramesParsesBack) {
  const auto log = std::filesystem::temp_directory_path() / "akfilc-candump-test.log";
  std::filesystem::remove(log);
  // candump in the background (it ends by itself 10 s after the last frame, or when killed).
  const std::string pid = run("candump -L -T 10000 vcan0 > " + log.string() + " 2>&1 & echo $!");
  ASSERT_FALSE(pid.empty());
  const auto read_log = [&log] {
    std::vector<Frame> frames;
    std::ifstream in(log);
    for (std::string line; std::getline(in, line);) {
      if (auto f = parse_frame(line)) {
        frames.push_back(*f);
      }
    }
    return frames;
  };
  auto bus = open();
  // candump takes a while to start (longer in a VM): probe until it logs, instead of sleeping.
  const Frame probe = Frame::standard(0x7FF);
  std::size_t probes = 0;
  for (int i = 0; i < 200 && read_log().empty(); ++i) {
    ASSERT_FALSE(bus.send(probe));
    ++probes;
    std::this_thread::sleep_for(50ms);
  }
  std::this_thread::sleep_for(100ms);
  const std::size_t seen_probes = read_log().size();
  ASSERT_GT(seen_probes, 0U) << "candump never logged a frame";
  const std::vector<Frame> sent = {
      co::encode(co::Sync{}), co::encode(co::Tpdo1{co::NodeId(1), 0x0237, -42}),
      co::encode(co::Heartbeat{co::NodeId(1), co::NmtState::operational})};
  for (const Frame& f : sent) {
    ASSERT_FALSE(bus.send(f));
  }
  std::vector<Frame> logged;
  for (int i = 0; i < 200 && logged.size() < seen_probes + sent.size(); ++i) {
    std::this_thread::sleep_for(50ms);
    logged = read_log();
  }
  run("kill " + pid);
  ASSERT_EQ(logged.size(), seen_probes + sent.size()) << "candump log:\n"
                                                      << run("cat " + log.string());
  EXPECT_LE(seen_probes, probes);
  for (std::size_t i = 0; i < seen_probes; ++i) {
    EXPECT_EQ(logged[i], probe);
  }
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(logged[seen_probes + i], sent[i]);
    EXPECT_TRUE(logged[seen_probes + i].timestamp.has_value());
  }
  std::filesystem::remove(log);
}

TEST_F(Vcan, CansendFrameArrives) {
  auto bus = open();
  ASSERT_EQ(std::system("cansend vcan0 702#05"), 0);
  Frame f;
  ASSERT_FALSE(bus.receive(f, 2s));
  const auto d = co::decode(f);
  ASSERT_NE(d.get<co::Heartbeat>(), nullptr) << f;
  EXPECT_EQ(d.get<co::Heartbeat>()->node, co::NodeId(2));
  EXPECT_EQ(d.get<co::Heartbeat>()->state, co::NmtState::operational);
}

TEST_F(Vcan, ErrorFramesBecomeBusState) {
  auto writer = open();
  SocketCanOptions o;
  o.interface = "vcan0";
  o.deliver_error_frames = true;
  SocketCanBus monitor(o);
  auto node = open();
  Frame e;
  e.error = true;
  e.id = error_class::kController | error_class::kCounters;
  e.dlc = 8;
  e.data[1] = controller_error::kTxPassive;
  e.data[6] = 130;
  ASSERT_FALSE(writer.send(e));
  Frame busoff;
  busoff.error = true;
  busoff.id = error_class::kBusOff;
  busoff.dlc = 8;
  ASSERT_FALSE(writer.send(busoff));
  const auto got = drain(monitor);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0], e);
  EXPECT_EQ(got[1], busoff);
  EXPECT_EQ(monitor.status().state, BusState::bus_off);
  EXPECT_EQ(monitor.status().tx_error_counter, 130);

  // A node that does not deliver them still takes their state, and hands out only data frames.
  ASSERT_FALSE(writer.send(Frame::standard(0x181, {1})));
  const auto data = drain(node);
  ASSERT_EQ(data.size(), 1U);
  EXPECT_EQ(data[0], Frame::standard(0x181, {1}));
  EXPECT_EQ(node.status().state, BusState::bus_off);
  EXPECT_EQ(node.status().error_frames, 2U);
  EXPECT_EQ(node.status().bus_off_events, 1U);
}

TEST_F(Vcan, ReceiveTimesOutAndTheDescriptorPolls) {
  auto a = open();
  auto b = open();
  Frame f;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(b.receive(f, 50ms), std::errc::timed_out);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 50ms);
  EXPECT_EQ(b.receive(f, 0ns), std::errc::timed_out);
  pollfd p{b.fd(), POLLIN, 0};
  EXPECT_EQ(::poll(&p, 1, 0), 0);
  ASSERT_FALSE(a.send(Frame::standard(0x080)));
  EXPECT_EQ(::poll(&p, 1, 1000), 1);
  EXPECT_FALSE(b.receive(f, 0ns));
}

TEST_F(Vcan, InvalidFramesAreRefusedBeforeTheKernel) {
  auto a = open();
  EXPECT_EQ(a.send(Frame::standard(0x800)), std::errc::invalid_argument);
  EXPECT_EQ(a.status().send_failures, 1U);
}

TEST_F(Vcan, MissingOrNonCanInterfacesAreNamedInTheError) {
  try {
    open("vcan9");
    FAIL() << "vcan9 opened";
  } catch (const std::system_error& e) {
    EXPECT_EQ(e.code().value(), ENODEV) << e.what();
    EXPECT_NE(std::string(e.what()).find("'vcan9'"), std::string::npos) << e.what();
  }
  try {
    open("lo");
    FAIL() << "lo opened as a CAN interface";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("'lo'"), std::string::npos) << e.what();
  }
}

// Not a pass/fail criterion (the VM's timing says little about the machine): the write-to-read
// latency through the kernel, printed for the record.
TEST_F(Vcan, WriteToReadLatency) {
  auto a = open();
  auto b = open();
  std::vector<double> us;
  for (int i = 0; i < 2000; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_FALSE(a.send(Frame::standard(0x181, {1, 2, 3, 4, 5, 6})));
    Frame f;
    ASSERT_FALSE(b.receive(f, 1s));
    us.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(us.begin(), us.end());
  std::printf("vcan write-to-read latency over %zu frames: p50 %.1f us, p99 %.1f us, max %.1f us\n",
              us.size(), us[us.size() / 2], us[us.size() * 99 / 100], us.back());
  EXPECT_EQ(b.status().rx_dropped, 0U);
}

}  // namespace
}  // namespace akfilc::can
