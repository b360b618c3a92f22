#pragma once
// candump recording a SocketCAN interface for a test, and its log read back with the frames its
// own socket dropped: a count a test can add, so that its verdict does not depend on whether a
// loaded machine let candump keep up.

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <akfilc/can/frame.hpp>
#include <akfilc/can/socketcan_bus.hpp>

namespace akfilc::test {

/// candump recording `interface`: ahead of the test's own threads, with a socket buffer that
/// rides out a VM stall, reporting what its socket dropped anyway (-d), one line per frame as it
/// is read (stdbuf -oL: the log shows how far it has got; see stop_candump).
inline std::vector<std::string> candump_command(const std::string& interface) {
  return {"stdbuf", "-oL", "chrt", "-f", "70", "candump", "-r", "8388608", "-d", "-L", interface};
}

/// The frame a test puts on the bus when it is done recording: no CANopen object uses 0x7F0
/// (the decoders reject it as unknown, the daemon's socket filters it out), and read_candump
/// leaves it out of the frames.
inline can::Frame candump_sentinel() {
  can::Frame f;
  f.id = 0x7F0;
  f.dlc = 8;
  f.data = {'A', 'K', 'F', '-', 'E', 'N', 'D', '!'};
  return f;
}

struct CandumpLog {
  std::vector<can::Frame> frames;
  std::vector<std::string> unparsable;  ///< lines neither a frame nor a drop report
  std::size_t dropped = 0;              ///< frames candump's socket lost (its -d report)
  bool sentinel = false;                ///< the log reached candump_sentinel()
};

inline CandumpLog read_candump(const std::string& path) {
  static const std::regex drop(R"(^DROPCOUNT: .*total drops ([0-9]+))");
  CandumpLog out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, drop)) {
      out.dropped = std::max<std::size_t>(out.dropped, std::stoul(m[1].str()));
    } else if (auto f = can::parse_frame(line)) {
      if (f->id == candump_sentinel().id && f->data == candump_sentinel().data) {
        out.sentinel = true;
        continue;
      }
      out.frames.push_back(*f);
    } else {
      out.unparsable.push_back(line);
    }
  }
  return out;
}

/// Before stopping a candump recording: sends the sentinel and waits until candump has logged
/// it. candump reads its socket in order, so then every frame before it is in the log, however
/// far behind a loaded machine had left it. False if it did not get there within `timeout_s`.
inline bool candump_caught_up(const std::string& dump, const std::string& interface,
                              double timeout_s = 60.0) {
  {
    can::SocketCanOptions o;
    o.interface = interface;
    o.error_frames = false;
    can::SocketCanBus bus(o);
    if (bus.send(candump_sentinel())) return false;
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  // The log's text, not its frames: a search each time, where parsing a long log is not cheap.
  const std::string sentinel = " " + can::to_string(candump_sentinel());
  const auto logged = [&] {
    std::ifstream in(dump);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    return text.find(sentinel) != std::string::npos;
  };
  while (!logged()) {
    if (std::chrono::steady_clock::now() >= until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

}  // namespace akfilc::test
