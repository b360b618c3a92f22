// libFuzzer target: the learned-state file (persistence/state_file.hpp).
//
// Three views of each input:
// 1. parse_state on the bytes as they are: magic, version, length and checksum checks.
// 2. The same bytes "resealed": magic, version 1, the length field and the CRC-32 rewritten to
//    fit, so the fuzzer reaches the body's parser (axis and array counts, lengths, duplicate
//    names) instead of spending its runs on the checksum.
// 3. load_state on the raw bytes as learning_state.bin in a temporary directory of this process
//    (the file-reading path: open, fstat, size limit, read).
//
// Invariants: parse_state never throws and explains every refusal; a state that parses
// serialises back to exactly the bytes it came from (the format has one encoding per state) and
// parses again to the same state, doubles bit for bit; load_state loads exactly what
// parse_state accepts (with the file's own hash) and refuses it, naming the file, otherwise.
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>
#include <zlib.h>

#include "fuzz_support.hpp"
#include <akfilc/persistence/state_file.hpp>

namespace {

namespace fs = std::filesystem;
namespace ps = akfilc::persistence;

[[noreturn]] void violated(const std::string& what) {
  std::fprintf(stderr, "fuzz_state_file: invariant violated: %s\n", what.c_str());
  std::abort();
}

void check(bool ok, const std::string& what) {
  if (!ok) violated(what);
}

const fs::path& work_dir() {
  return akfilc::fuzz::work_dir("akfilc-fuzz-state");
}

bool same_doubles(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::bit_cast<std::uint64_t>(a[i]) != std::bit_cast<std::uint64_t>(b[i])) return false;
  }
  return true;
}

bool same_state(const ps::LearningState& a, const ps::LearningState& b) {
  if (a.format_version != b.format_version || a.config_hash != b.config_hash ||
      a.next_trial != b.next_trial || a.axes.size() != b.axes.size()) {
    return false;
  }
  for (std::size_t j = 0; j < a.axes.size(); ++j) {
    const ps::AxisState& x = a.axes[j];
    const ps::AxisState& y = b.axes[j];
    if (x.name != y.name || x.arrays.size() != y.arrays.size()) return false;
    for (std::size_t k = 0; k < x.arrays.size(); ++k) {
      if (x.arrays[k].first != y.arrays[k].first) return false;
      if (!same_doubles(x.arrays[k].second, y.arrays[k].second)) return false;
    }
  }
  return true;
}

// Parses; on success checks the round trip. Returns whether it parsed.
bool parse_and_round_trip(const std::uint8_t* data, std::size_t size, const char* view,
                          ps::LearningState& state) {
  std::string error;
  if (!ps::parse_state(data, size, state, error)) {
    check(!error.empty(), std::string(view) + ": parse_state refused without a reason");
    return false;
  }
  check(state.format_version == ps::kStateFormatVersion && state.next_trial >= 0,
        std::string(view) + ": parsed a state of another version or a negative trial");
  std::vector<std::uint8_t> again;
  try {
    again = ps::serialize_state(state);
  } catch (const ps::StateError& e) {
    violated(std::string(view) + ": a parsed state does not serialise: " + e.what());
  }
  check(again.size() == size && std::memcmp(again.data(), data, size) == 0,
        std::string(view) + ": serialize_state(parse_state(bytes)) != bytes");
  ps::LearningState back;
  check(ps::parse_state(again.data(), again.size(), back, error) && same_state(state, back),
        std::string(view) + ": the re-serialised state parses to another state");
  for (const ps::AxisState& a : state.axes) {
    for (const ps::NamedArray& arr : a.arrays) {
      check(same_doubles(a.get(arr.first), arr.second), "AxisState::get finds another array");
    }
  }
  return true;
}

// Magic, version 1, length and CRC-32 made to fit the bytes (offsets as in
// src/persistence/state_format.cpp).
std::vector<std::uint8_t> resealed(const std::uint8_t* data, std::size_t size) {
  constexpr std::size_t kMinFileBytes = 44;
  std::vector<std::uint8_t> b(data, data + size);
  if (b.size() < kMinFileBytes) b.resize(kMinFileBytes, 0);
  static constexpr std::uint8_t kMagic[8] = {0x89, 'A', 'K', 'F', 'S', 'T', '\r', '\n'};
  std::memcpy(b.data(), kMagic, sizeof kMagic);
  const auto put = [&](std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i)
      b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  };
  put(8, ps::kStateFormatVersion, 4);
  put(12, b.size(), 8);
  const std::size_t body = b.size() - 4;
  put(body, static_cast<std::uint32_t>(crc32_z(crc32_z(0L, Z_NULL, 0), b.data(), body)), 4);
  return b;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ps::LearningState raw_state;
  const bool raw_ok = parse_and_round_trip(data, size, "raw", raw_state);

  const std::vector<std::uint8_t> sealed = resealed(data, size);
  ps::LearningState sealed_state;
  parse_and_round_trip(sealed.data(), sealed.size(), "resealed", sealed_state);

  const fs::path file = work_dir() / "learning_state.bin";
  akfilc::fuzz::write_file(file, data, size);
  const std::uint64_t hash = raw_ok ? raw_state.config_hash : 0;
  const ps::LoadResult r = ps::load_state(work_dir().string(), hash);
  if (raw_ok) {
    check(r.status == ps::LoadStatus::loaded,
          "load_state refused what parse_state accepts: " + r.message);
    check(same_state(r.state, raw_state), "load_state loaded another state than parse_state");
  } else {
    check(r.status == ps::LoadStatus::refused, "load_state did not refuse what parse_state does");
    check(r.message.find(file.string()) != std::string::npos,
          "load_state's refusal does not name the file: " + r.message);
  }
  if (raw_ok) {
    const ps::LoadResult other = ps::load_state(work_dir().string(), ~raw_state.config_hash);
    check(other.status == ps::LoadStatus::refused, "load_state ignored the configuration hash");
  }
  return 0;
}
