#include <algorithm>
#include <charconv>
#include <cstdio>
#include <ostream>

#include <akfilc/can/frame.hpp>

namespace akfilc::can {

namespace {

// Linux' CAN_ERR_FLAG: candump -L shows error frames with it in the 8-digit identifier.
constexpr std::uint32_t kErrorFlag = 0x20000000U;

Frame make(std::uint32_t id, bool extended, std::initializer_list<std::uint8_t> bytes) {
  Frame f;
  f.id = id;
  f.extended = extended;
  f.dlc = static_cast<std::uint8_t>(std::min<std::size_t>(bytes.size(), 255));
  std::copy_n(bytes.begin(), std::min(bytes.size(), Frame::kMaxDlc), f.data.begin());
  return f;
}

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  return -1;
}

}  // namespace

Frame Frame::standard(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  return make(id, false, bytes);
}

Frame Frame::extended_id(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  return make(id, true, bytes);
}

bool Frame::valid() const noexcept {
  if (dlc > kMaxDlc || (remote && error)) {
    return false;
  }
  if (error) {
    return id <= kExtendedIdMask;
  }
  return id <= (extended ? kExtendedIdMask : kStandardIdMask);
}

bool operator==(const Frame& a, const Frame& b) noexcept {
  if (a.id != b.id || a.extended != b.extended || a.remote != b.remote || a.error != b.error ||
      a.dlc != b.dlc) {
    return false;
  }
  if (a.remote) {
    return true;
  }
  const std::size_t n = std::min<std::size_t>(a.dlc, Frame::kMaxDlc);
  return std::equal(a.data.begin(), a.data.begin() + static_cast<std::ptrdiff_t>(n),
                    b.data.begin());
}

std::string to_string(const Frame& f) {
  char buf[64];
  int n = 0;
  if (f.error) {
    n = std::snprintf(buf, sizeof buf, "%08X#", static_cast<unsigned>(f.id | kErrorFlag));
  } else if (f.extended) {
    n = std::snprintf(buf, sizeof buf, "%08X#", static_cast<unsigned>(f.id));
  } else {
    n = std::snprintf(buf, sizeof buf, "%03X#", static_cast<unsigned>(f.id));
  }
  std::string s(buf, static_cast<std::size_t>(n));
  if (f.remote) {
    s += 'R';
    if (f.dlc != 0) {
      s += std::to_string(f.dlc);
    }
    return s;
  }
  const std::size_t len = std::min<std::size_t>(f.dlc, Frame::kMaxDlc);
  for (std::size_t i = 0; i < len; ++i) {
    std::snprintf(buf, sizeof buf, "%02X", static_cast<unsigned>(f.data[i]));
    s += buf;
  }
  if (f.dlc > Frame::kMaxDlc) {
    s += "<dlc " + std::to_string(f.dlc) + ">";
  }
  return s;
}

std::ostream& operator<<(std::ostream& os, const Frame& f) {
  if (f.timestamp) {
    const auto us =
        std::chrono::duration_cast<std::chrono::microseconds>(f.timestamp->time_since_epoch())
            .count();
    char buf[40];
    std::snprintf(buf, sizeof buf, "(%lld.%06lld) ", static_cast<long long>(us / 1000000),
                  static_cast<long long>(us % 1000000));
    os << buf;
  }
  return os << to_string(f);
}

std::optional<Frame> parse_frame(std::string_view text) {
  Frame f;
  // Optional candump -L prefix: "(seconds.micros) interface ".
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) {
    text.remove_prefix(1);
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' ')) {
    text.remove_suffix(1);
  }
  if (!text.empty() && text.front() == '(') {
    const auto close = text.find(')');
    const auto dot = text.find('.');
    if (close == std::string_view::npos || dot == std::string_view::npos || dot > close) {
      return std::nullopt;
    }
    long long sec = 0;
    long long usec = 0;
    const char* b = text.data();
    if (std::from_chars(b + 1, b + dot, sec).ptr != b + dot) {
      return std::nullopt;
    }
    const auto frac = text.substr(dot + 1, close - dot - 1);
    if (frac.size() != 6 || std::from_chars(frac.data(), frac.data() + frac.size(), usec).ptr !=
                                frac.data() + frac.size()) {
      return std::nullopt;
    }
    // FrameClock counts nanoseconds in 64 bits (until the year 2262): converting a larger time
    // overflowed a signed integer (undefined behaviour; found by tests/fuzz).
    constexpr long long kMaxSeconds =
        std::chrono::duration_cast<std::chrono::seconds>(FrameClock::duration::max()).count() - 1;
    if (sec > kMaxSeconds || sec < -kMaxSeconds) {
      return std::nullopt;
    }
    f.timestamp = FrameClock::time_point(std::chrono::duration_cast<FrameClock::duration>(
        std::chrono::seconds(sec) + std::chrono::microseconds(usec)));
    text.remove_prefix(close + 1);
    while (!text.empty() && text.front() == ' ') {
      text.remove_prefix(1);
    }
    const auto space = text.find(' ');
    if (space == std::string_view::npos) {
      return std::nullopt;  // no interface name
    }
    text.remove_prefix(space + 1);
    while (!text.empty() && text.front() == ' ') {
      text.remove_prefix(1);
    }
  }

  const auto hash = text.find('#');
  if (hash != 3 && hash != 8) {
    return std::nullopt;
  }
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < hash; ++i) {
    const int d = hex_digit(text[i]);
    if (d < 0) {
      return std::nullopt;
    }
    id = (id << 4) | static_cast<std::uint32_t>(d);
  }
  if (hash == 8) {
    if (id & kErrorFlag) {
      f.error = true;
      id &= ~kErrorFlag;
    } else {
      f.extended = true;
    }
    if (id > Frame::kExtendedIdMask) {
      return std::nullopt;
    }
  } else if (id > Frame::kStandardIdMask) {
    return std::nullopt;
  }
  f.id = id;

  auto payload = text.substr(hash + 1);
  if (!payload.empty() && (payload.front() == 'R' || payload.front() == 'r')) {
    f.remote = true;
    payload.remove_prefix(1);
    if (payload.empty()) {
      return f;
    }
    if (payload.size() != 1 || payload[0] < '0' || payload[0] > '8') {
      return std::nullopt;
    }
    f.dlc = static_cast<std::uint8_t>(payload[0] - '0');
    return f;
  }
  std::size_t n = 0;
  for (std::size_t i = 0; i < payload.size();) {
    if (payload[i] == '.') {  // cansend allows dots between bytes
      ++i;
      continue;
    }
    if (i + 1 >= payload.size() || n == Frame::kMaxDlc) {
      return std::nullopt;
    }
    const int hi = hex_digit(payload[i]);
    const int lo = hex_digit(payload[i + 1]);
    if (hi < 0 || lo < 0) {
      return std::nullopt;
    }
    f.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  f.dlc = static_cast<std::uint8_t>(n);
  return f;
}

}  // namespace akfilc::can
