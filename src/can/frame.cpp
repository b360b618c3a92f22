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

namespace {

void trim_line(std::string_view& text) noexcept {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) {
    text.remove_prefix(1);
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' ')) {
    text.remove_suffix(1);
  }
}

void skip_spaces(std::string_view& text) noexcept {
  while (!text.empty() && text.front() == ' ') {
    text.remove_prefix(1);
  }
}

// The "seconds" and the six-digit "micros" of a candump -L stamp; empty when malformed.
std::optional<FrameClock::time_point> parse_timestamp(std::string_view seconds,
                                                      std::string_view micros) noexcept {
  long long sec = 0;
  long long usec = 0;
  const char* end = seconds.data() + seconds.size();
  if (std::from_chars(seconds.data(), end, sec).ptr != end) {
    return std::nullopt;
  }
  if (micros.size() != 6 ||
      std::from_chars(micros.data(), micros.data() + micros.size(), usec).ptr !=
          micros.data() + micros.size()) {
    return std::nullopt;
  }
  // FrameClock counts nanoseconds in 64 bits (until the year 2262): converting a later time
  // would overflow a signed integer.
  constexpr long long kMaxSeconds =
      std::chrono::duration_cast<std::chrono::seconds>(FrameClock::duration::max()).count() - 1;
  if (sec > kMaxSeconds || sec < -kMaxSeconds) {
    return std::nullopt;
  }
  return FrameClock::time_point(std::chrono::duration_cast<FrameClock::duration>(
      std::chrono::seconds(sec) + std::chrono::microseconds(usec)));
}

// Removes the "(seconds.micros) interface " prefix of a candump -L line from text, storing the
// time in f.timestamp. False when the prefix is malformed.
bool take_candump_prefix(std::string_view& text, Frame& f) noexcept {
  const auto close = text.find(')');
  const auto dot = text.find('.');
  if (close == std::string_view::npos || dot == std::string_view::npos || dot > close) {
    return false;
  }
  f.timestamp = parse_timestamp(text.substr(1, dot - 1), text.substr(dot + 1, close - dot - 1));
  if (!f.timestamp) {
    return false;
  }
  text.remove_prefix(close + 1);
  skip_spaces(text);
  const auto space = text.find(' ');
  if (space == std::string_view::npos) {
    return false;  // no interface name
  }
  text.remove_prefix(space + 1);
  skip_spaces(text);
  return true;
}

// The hex digits before '#': 3 for a standard identifier, 8 for an extended one or for an error
// frame's class bits (with CAN_ERR_FLAG set). False when malformed or out of range.
bool parse_id(std::string_view digits, Frame& f) noexcept {
  std::uint32_t id = 0;
  for (const char c : digits) {
    const int d = hex_digit(c);
    if (d < 0) {
      return false;
    }
    id = (id << 4) | static_cast<std::uint32_t>(d);
  }
  if (digits.size() == 8) {
    if (id & kErrorFlag) {
      f.error = true;
      id &= ~kErrorFlag;
    } else {
      f.extended = true;
    }
    if (id > Frame::kExtendedIdMask) {
      return false;
    }
  } else if (id > Frame::kStandardIdMask) {
    return false;
  }
  f.id = id;
  return true;
}

// What follows the 'R' of a remote frame: nothing, or the requested dlc as one digit.
bool parse_remote_dlc(std::string_view rest, Frame& f) noexcept {
  f.remote = true;
  if (rest.empty()) {
    return true;
  }
  if (rest.size() != 1 || rest[0] < '0' || rest[0] > '8') {
    return false;
  }
  f.dlc = static_cast<std::uint8_t>(rest[0] - '0');
  return true;
}

// Up to 8 data bytes as pairs of hex digits, which cansend allows to separate with dots.
bool parse_data(std::string_view payload, Frame& f) noexcept {
  std::size_t n = 0;
  for (std::size_t i = 0; i < payload.size();) {
    if (payload[i] == '.') {
      ++i;
      continue;
    }
    if (i + 1 >= payload.size() || n == Frame::kMaxDlc) {
      return false;
    }
    const int hi = hex_digit(payload[i]);
    const int lo = hex_digit(payload[i + 1]);
    if (hi < 0 || lo < 0) {
      return false;
    }
    f.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  f.dlc = static_cast<std::uint8_t>(n);
  return true;
}

}  // namespace

std::optional<Frame> parse_frame(std::string_view text) {
  Frame f;
  trim_line(text);
  if (!text.empty() && text.front() == '(' && !take_candump_prefix(text, f)) {
    return std::nullopt;
  }
  const auto hash = text.find('#');
  if ((hash != 3 && hash != 8) || !parse_id(text.substr(0, hash), f)) {
    return std::nullopt;
  }
  const auto payload = text.substr(hash + 1);
  const bool ok = (!payload.empty() && (payload.front() == 'R' || payload.front() == 'r'))
                      ? parse_remote_dlc(payload.substr(1), f)
                      : parse_data(payload, f);
  if (!ok) {
    return std::nullopt;
  }
  return f;
}

}  // namespace akfilc::can
