#pragma once
// What the state file tests share: a fresh directory per test, raw bytes, awkward states.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>
#include <zlib.h>

#include <gtest/gtest.h>

#include <akfilc/persistence/state_file.hpp>

namespace akfilc::persistence::state_file_test {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

constexpr std::uint64_t kHash = 0x0123456789abcdefULL;

// A fresh directory per test, removed afterwards even if a test made parts of it read-only.
class StateFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = ::testing::TempDir() + "akfilc-persist-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr) << std::strerror(errno);
    root_ = tmpl;
    dir_ = (root_ / "state").string();
  }
  void TearDown() override {
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(root_, ec)) {
      fs::permissions(e.path(), fs::perms::owner_all, fs::perm_options::add, ec);
    }
    fs::remove_all(root_, ec);
  }
  fs::path root_;
  std::string dir_;
};

inline Bytes read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A new inode each time: rewriting a truncated file makes ext4 flush it on close
// (auto_da_alloc), which would make the thousand-file tests slow.
inline void write_bytes(const std::string& path, const std::uint8_t* data, std::size_t size) {
  ::unlink(path.c_str());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  ASSERT_TRUE(out.good()) << path;
}

inline double from_bits(std::uint64_t b) {
  return std::bit_cast<double>(b);
}

// Bitwise equality: == on doubles would call -0.0 equal to 0.0 and NaN unequal to itself.
inline ::testing::AssertionResult same_bits(const LearningState& a, const LearningState& b) {
  if (a.format_version != b.format_version || a.config_hash != b.config_hash ||
      a.next_trial != b.next_trial || a.axes.size() != b.axes.size()) {
    return ::testing::AssertionFailure() << "header or axis count differs";
  }
  for (std::size_t i = 0; i < a.axes.size(); ++i) {
    const AxisState& x = a.axes[i];
    const AxisState& y = b.axes[i];
    if (x.name != y.name || x.arrays.size() != y.arrays.size()) {
      return ::testing::AssertionFailure() << "axis " << i << " differs";
    }
    for (std::size_t j = 0; j < x.arrays.size(); ++j) {
      const auto& [kx, vx] = x.arrays[j];
      const auto& [ky, vy] = y.arrays[j];
      if (kx != ky || vx.size() != vy.size()) {
        return ::testing::AssertionFailure() << "array " << x.name << "/" << kx << " differs";
      }
      for (std::size_t k = 0; k < vx.size(); ++k) {
        if (std::bit_cast<std::uint64_t>(vx[k]) != std::bit_cast<std::uint64_t>(vy[k])) {
          return ::testing::AssertionFailure() << x.name << "/" << kx << "[" << k << "] differs";
        }
      }
    }
  }
  return ::testing::AssertionSuccess();
}

inline LearningState awkward_state() {
  LearningState s;
  s.config_hash = kHash;
  s.next_trial = 1234567890123LL;
  AxisState x;
  x.name = "x";
  x.put("special",
        {0.0, -0.0, std::numeric_limits<double>::denorm_min(),
         -std::numeric_limits<double>::denorm_min(), from_bits(0x000FFFFFFFFFFFFFULL),
         std::numeric_limits<double>::min(), std::numeric_limits<double>::max(),
         std::numeric_limits<double>::lowest(), std::numeric_limits<double>::infinity(),
         -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
         from_bits(0x7FF0000000000001ULL) /* signalling NaN */,
         from_bits(0xFFF8DEADBEEF0001ULL) /* negative NaN with payload */, 0.1, 1.0 / 3.0,
         std::nextafter(1.0, 2.0)});
  x.put("empty", {});
  std::vector<double> big(250000);
  std::mt19937_64 rng(42);
  for (double& d : big) d = from_bits(rng());  // every bit pattern, NaNs included
  x.put("u_next", std::move(big));
  s.axes.push_back(std::move(x));
  AxisState y;
  y.name = "y axis \xc3\xa4";  // names are bytes; UTF-8 passes through
  y.put("P", {1e-300, -1e300});
  y.put("", {42.0});
  s.axes.push_back(std::move(y));
  AxisState z;
  z.name = "z";  // an axis with no arrays
  s.axes.push_back(std::move(z));
  return s;
}

inline LearningState small_state() {
  LearningState s;
  s.config_hash = kHash;
  s.next_trial = 7;
  AxisState x;
  x.name = "x";
  x.put("u", {1.5, -0.0, 3.0});
  x.put("e", {});
  s.axes.push_back(std::move(x));
  AxisState y;
  y.name = "y";
  y.put("P", {2.0});
  s.axes.push_back(std::move(y));
  return s;
}

// The file's CRC recomputed after a test edits the body, so the parser's other checks are what
// is tested, not the checksum.
inline void reseal(Bytes& b) {
  const std::size_t body = b.size() - 4;
  const auto crc = static_cast<std::uint32_t>(crc32_z(0, b.data(), body));
  for (std::size_t i = 0; i < 4; ++i) b[body + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

inline void put_le(Bytes& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i)
    b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace akfilc::persistence::state_file_test
