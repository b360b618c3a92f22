// The learned-state file's bytes: encoding and decoding (the file I/O is in state_file.cpp).
//
// Format, version 1. All integers little-endian, no padding, no alignment.
//
//   offset  size  field
//        0     8  magic 89 41 4B 46 53 54 0D 0A  ("\x89AKFST\r\n")
//        8     4  u32 format version (1)
//       12     8  u64 total file length in bytes, checksum included
//       20     8  u64 config hash
//       28     8  i64 next trial (>= 0)
//       36     4  u32 axis count
//       40        axes, each:
//                   u32 name length, name bytes (no terminator)
//                   u32 array count, then arrays, each:
//                     u32 key length, key bytes
//                     u64 element count, then the elements as IEEE 754 binary64 bit patterns
//                     (u64 little-endian), so every double, -0.0, denormals and NaN payloads
//                     included, comes back bit for bit
//   end-4      4  u32 CRC-32 (zlib's crc32, the ISO-HDLC/PNG CRC) of every byte before it
//
// Why this shape:
// - The magic's 0x89 and CR LF catch 7-bit and newline-translating copies, as in PNG.
// - Magic and version are the first 12 bytes in every version, present and future: a reader can
//   always say "this is a state file of version N" even when it cannot parse version N, so a
//   newer file is refused as newer, not as corrupt.
// - The length field turns a truncated file into "truncated" rather than a checksum mismatch.
// - CRC-32 detects every single-bit error, every burst up to 32 bits and every odd number of bit
//   errors at these sizes; it guards against storage and copy errors, not against tampering.
//   zlib is used rather than a hand-rolled table because it is tested and everywhere.
// - Every length field is checked against the bytes actually left before anything is allocated,
//   so a corrupt count can never ask for 10^12 elements; the checksum would catch it too, but
//   the parser must also be safe on inputs whose checksum happens to be right.
// - Duplicate axis names or array keys are refused both ways: AxisState::get would silently see
//   only the first.

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <limits>
#include <set>
#include <zlib.h>

#include "state_format_detail.hpp"
#include <akfilc/persistence/state_file.hpp>

namespace akfilc::persistence {

std::string detail::hex(std::uint64_t v, int digits) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(static_cast<std::size_t>(digits) + 2, '0');
  s[1] = 'x';
  for (std::size_t i = s.size() - 1; i >= 2; --i) {
    s[i] = kDigits[v & 0xF];
    v >>= 4;
  }
  return s;
}

namespace {

static_assert(std::numeric_limits<double>::is_iec559 && sizeof(double) == 8,
              "the state format stores IEEE 754 binary64");

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'A', 'K', 'F', 'S', 'T', '\r', '\n'};
constexpr std::size_t kHeaderBytes = 40;  // up to and including the axis count
constexpr std::size_t kChecksumBytes = 4;
constexpr std::size_t kMinFileBytes = kHeaderBytes + kChecksumBytes;

std::uint32_t checksum(const std::uint8_t* data, std::size_t size) {
  return static_cast<std::uint32_t>(crc32_z(crc32_z(0L, Z_NULL, 0), data, size));
}

// ---- encoding --------------------------------------------------------------------------------

class Writer {
 public:
  explicit Writer(std::size_t reserve) { bytes_.reserve(reserve); }
  void u32(std::uint32_t v) { le(v, 4); }
  void u64(std::uint64_t v) { le(v, 8); }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes_.insert(bytes_.end(), b, b + n);
  }
  void str(const std::string& s, const char* what) {
    if (s.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw StateError(std::string("state: ") + what + " longer than 2^32-1 bytes");
    }
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void doubles(const std::vector<double>& v) {
    u64(v.size());
    if constexpr (std::endian::native == std::endian::little) {
      raw(v.data(), v.size() * sizeof(double));  // the bit patterns are already in file order
    } else {
      for (double d : v) u64(std::bit_cast<std::uint64_t>(d));
    }
  }
  std::vector<std::uint8_t>& bytes() { return bytes_; }
  void patch_u64(std::size_t at, std::uint64_t v) {
    for (std::size_t i = 0; i < 8; ++i) bytes_[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t> bytes_;
};

std::uint32_t count32(std::size_t n, const char* what) {
  if (n > std::numeric_limits<std::uint32_t>::max()) {
    throw StateError(std::string("state: more than 2^32-1 ") + what);
  }
  return static_cast<std::uint32_t>(n);
}

void check_content(const LearningState& state) {
  if (state.next_trial < 0) {
    throw StateError("state: next trial " + std::to_string(state.next_trial) + " is negative");
  }
  std::set<std::string> axis_names;
  for (const AxisState& axis : state.axes) {
    if (!axis_names.insert(axis.name).second) {
      throw StateError("state: axis name '" + axis.name + "' appears twice");
    }
    std::set<std::string> keys;
    for (const NamedArray& a : axis.arrays) {
      if (!keys.insert(a.first).second) {
        throw StateError("state: axis '" + axis.name + "' has array '" + a.first + "' twice");
      }
    }
  }
}

// ---- decoding --------------------------------------------------------------------------------

// Bounds-checked reads over the body; the first failure sticks and names the field.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : p_(data), left_(size) {}
  std::size_t left() const { return left_; }
  bool u32(std::uint32_t& v) {
    std::uint64_t w = 0;
    if (!le(w, 4)) return false;
    v = static_cast<std::uint32_t>(w);
    return true;
  }
  bool u64(std::uint64_t& v) { return le(v, 8); }
  bool str(std::string& s) {
    std::uint32_t n = 0;
    if (!u32(n) || n > left_) return false;
    s.assign(reinterpret_cast<const char*>(p_), n);
    skip(n);
    return true;
  }
  // Checks the count against the remaining bytes before allocating: count <= left / 8 cannot
  // overflow, unlike count * 8 <= left.
  bool doubles(std::vector<double>& v) {
    std::uint64_t n = 0;
    if (!u64(n) || n > left_ / sizeof(double)) return false;
    v.resize(static_cast<std::size_t>(n));
    if constexpr (std::endian::native == std::endian::little) {
      if (n > 0) std::memcpy(v.data(), p_, v.size() * sizeof(double));
      skip(v.size() * sizeof(double));
    } else {
      for (double& d : v) {
        std::uint64_t w = 0;
        le(w, 8);
        d = std::bit_cast<double>(w);
      }
    }
    return true;
  }

 private:
  bool le(std::uint64_t& v, int n) {
    if (left_ < static_cast<std::size_t>(n)) return false;
    v = 0;
    for (int i = 0; i < n; ++i) v |= std::uint64_t{p_[i]} << (8 * i);
    skip(static_cast<std::size_t>(n));
    return true;
  }
  void skip(std::size_t n) {
    p_ += n;
    left_ -= n;
  }
  const std::uint8_t* p_;
  std::size_t left_;
};

std::uint64_t read_le(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t{p[i]} << (8 * i);
  return v;
}

}  // namespace

const std::vector<double>& AxisState::get(const std::string& key) const {
  for (const NamedArray& a : arrays) {
    if (a.first == key) return a.second;
  }
  std::string have;
  for (const NamedArray& a : arrays) have += (have.empty() ? "" : ", ") + a.first;
  throw StateError("state: axis '" + name + "' has no array '" + key +
                   "' (it has: " + (have.empty() ? "none" : have) + ")");
}

void AxisState::put(const std::string& key, std::vector<double> values) {
  for (NamedArray& a : arrays) {
    if (a.first == key) {
      a.second = std::move(values);
      return;
    }
  }
  arrays.emplace_back(key, std::move(values));
}

std::vector<std::uint8_t> serialize_state(const LearningState& state) {
  check_content(state);
  std::size_t size = kMinFileBytes;
  for (const AxisState& axis : state.axes) {
    size += 8 + axis.name.size();
    for (const NamedArray& a : axis.arrays) size += 12 + a.first.size() + 8 * a.second.size();
  }
  Writer w(size);
  w.raw(kMagic.data(), kMagic.size());
  w.u32(state.format_version);
  w.u64(0);  // length, patched below
  w.u64(state.config_hash);
  w.u64(static_cast<std::uint64_t>(state.next_trial));
  w.u32(count32(state.axes.size(), "axes"));
  for (const AxisState& axis : state.axes) {
    w.str(axis.name, "axis name");
    w.u32(count32(axis.arrays.size(), "arrays in an axis"));
    for (const NamedArray& a : axis.arrays) {
      w.str(a.first, "array key");
      w.doubles(a.second);
    }
  }
  w.patch_u64(12, w.bytes().size() + kChecksumBytes);
  w.u32(checksum(w.bytes().data(), w.bytes().size()));
  return std::move(w.bytes());
}

namespace {

// Magic and version: the first 12 bytes in every version of the format.
bool check_version(const std::uint8_t* data, std::size_t size, std::string& error) {
  // The magic is compared over what is there first, so a short foreign file is "not a state
  // file" and only a short prefix of a real one is "truncated".
  if (size > 0 && std::memcmp(data, kMagic.data(), std::min(size, kMagic.size())) != 0) {
    error = "not an akf-ilc state file (bad magic bytes)";
    return false;
  }
  if (size < kMagic.size() + 4) {
    error = "truncated: " + std::to_string(size) + " bytes, shorter than any state file header";
    return false;
  }
  const auto version = static_cast<std::uint32_t>(read_le(data + 8, 4));
  if (version > kStateFormatVersion) {
    error = "written in format version " + std::to_string(version) +
            ", newer than this build reads (version " + std::to_string(kStateFormatVersion) +
            "); run the newer akf-ilc or remove the file to start over";
    return false;
  }
  if (version != kStateFormatVersion) {
    error = "unknown format version " + std::to_string(version) + " (this build reads version " +
            std::to_string(kStateFormatVersion) + ")";
    return false;
  }
  return true;
}

// The length field and the checksum, of a file whose version check_version accepted.
bool check_length_and_checksum(const std::uint8_t* data, std::size_t size, std::string& error) {
  if (size < kMinFileBytes) {
    error = "truncated: " + std::to_string(size) + " bytes, shorter than the " +
            std::to_string(kMinFileBytes) + "-byte minimum";
    return false;
  }
  const std::uint64_t length = read_le(data + 12, 8);
  if (length != size) {
    error = (length > size ? "truncated: header says " : "wrong length: header says ") +
            std::to_string(length) + " bytes, file has " + std::to_string(size);
    return false;
  }
  const std::size_t body = size - kChecksumBytes;
  const auto stored = static_cast<std::uint32_t>(read_le(data + body, 4));
  const std::uint32_t computed = checksum(data, body);
  if (stored != computed) {
    error = "corrupt: checksum mismatch (stored " + detail::hex(stored, 8) + ", computed " +
            detail::hex(computed, 8) + ")";
    return false;
  }
  return true;
}

bool parse_arrays(Reader& r, std::uint32_t array_count, AxisState& axis, std::string& error) {
  std::set<std::string> keys;
  for (std::uint32_t j = 0; j < array_count; ++j) {
    NamedArray a;
    if (!r.str(a.first) || !r.doubles(a.second)) {
      error = "corrupt: array " + std::to_string(j) + " of axis '" + axis.name +
              "' claims more data than the file holds";
      return false;
    }
    if (!keys.insert(a.first).second) {
      error = "corrupt: axis '" + axis.name + "' has array '" + a.first + "' twice";
      return false;
    }
    axis.arrays.push_back(std::move(a));
  }
  return true;
}

bool parse_axes(Reader& r, std::uint32_t axis_count, LearningState& s, std::string& error) {
  std::set<std::string> axis_names;
  for (std::uint32_t i = 0; i < axis_count; ++i) {
    AxisState axis;
    std::uint32_t array_count = 0;
    if (!r.str(axis.name) || !r.u32(array_count)) {
      error = "corrupt: axis " + std::to_string(i) + " of " + std::to_string(axis_count) +
              " runs past the end of the file";
      return false;
    }
    if (!axis_names.insert(axis.name).second) {
      error = "corrupt: axis '" + axis.name + "' appears twice";
      return false;
    }
    if (!parse_arrays(r, array_count, axis, error)) {
      return false;
    }
    s.axes.push_back(std::move(axis));
  }
  return true;
}

}  // namespace

bool parse_state(const std::uint8_t* data, std::size_t size, LearningState& out,
                 std::string& error) {
  if (!check_version(data, size, error) || !check_length_and_checksum(data, size, error)) {
    return false;
  }
  const std::size_t body = size - kChecksumBytes;
  Reader r(data + 20, body - 20);
  LearningState s;
  s.format_version = kStateFormatVersion;  // the only version check_version accepts
  std::uint64_t trial = 0;
  std::uint32_t axis_count = 0;
  r.u64(s.config_hash);  // cannot fail: body >= kHeaderBytes
  r.u64(trial);
  r.u32(axis_count);
  if (trial > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    error = "corrupt: negative next trial";
    return false;
  }
  s.next_trial = static_cast<std::int64_t>(trial);
  if (!parse_axes(r, axis_count, s, error)) {
    return false;
  }
  if (r.left() != 0) {
    error = "corrupt: " + std::to_string(r.left()) + " unexplained bytes after the last axis";
    return false;
  }
  out = std::move(s);
  return true;
}

}  // namespace akfilc::persistence
