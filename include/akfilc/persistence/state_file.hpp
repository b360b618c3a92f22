#pragma once
// The daemon's learned state on disk: what lets a restart resume at the next trial with the same
// input, bit for bit.
//
// Content: a format version, a hash of the configuration that matters for learning, the index of
// the next trial, and per axis a list of named arrays of doubles (the next input, the filter
// state, the predictor state, ...; each component of the core saves and restores its own).
// Doubles round-trip exactly.
//
// Writing is atomic: a temporary file in the same directory, fsync, rename over the old file,
// fsync of the directory; so a crash at any moment leaves either the old or the new file, never
// a torn one. A checksum covers the whole content. Loading refuses, with a message that names the
// file and what is wrong, a file that is truncated, fails its checksum, comes from a newer format
// version, or from another configuration; it never modifies or deletes the file it refused.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace akfilc::persistence {

inline constexpr std::uint32_t kStateFormatVersion = 1;

using NamedArray = std::pair<std::string, std::vector<double>>;

struct AxisState {
  std::string name;
  std::vector<NamedArray> arrays;
  /// The array called `key`; throws StateError if missing.
  const std::vector<double>& get(const std::string& key) const;
  void put(const std::string& key, std::vector<double> values);
};

struct LearningState {
  std::uint32_t format_version = kStateFormatVersion;
  std::uint64_t config_hash = 0;
  std::int64_t next_trial = 0;
  std::vector<AxisState> axes;
};

class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Files larger than this are refused unread: even 8 axes x 16 arrays x 10^5 samples is ~100 MB,
/// so anything bigger is not a state file, and reading it would only exhaust memory.
inline constexpr std::uint64_t kMaxStateFileBytes = std::uint64_t{1} << 30;

/// The state file inside a state directory (`<state_dir>/learning_state.bin`). Temporary files
/// of save_state are `<state file>.tmp-<pid>` next to it; nothing ever reads them.
std::string state_path(const std::string& state_dir);

/// Writes atomically (see the header comment), creating `state_dir` if missing, and afterwards
/// removes temporary files left by writers that died (their pid no longer exists). Throws
/// StateError naming the path and the system's reason on failure, and for a state this build
/// cannot write faithfully (format_version other than kStateFormatVersion, negative next_trial,
/// duplicate axis names or duplicate array keys within an axis); the old file is then intact.
/// Calls within one process are serialized; two processes must not share a state directory.
void save_state(const std::string& state_dir, const LearningState& state);

/// The bytes save_state writes, with `state.format_version` written as given (so tests and tools
/// can produce files of other versions). Throws StateError for the content errors of save_state
/// other than the version.
std::vector<std::uint8_t> serialize_state(const LearningState& state);

/// Decodes a whole state file held in memory: checks magic, version, length, checksum and every
/// length field against the bytes actually present (so a corrupt count never causes a large
/// allocation). On failure returns false with `error` saying what is wrong (without the path) and
/// `out` unspecified. Does not check the config hash. Never throws for any input except
/// std::bad_alloc for a genuine file, which makes it a libFuzzer entry point as it stands.
bool parse_state(const std::uint8_t* data, std::size_t size, LearningState& out,
                 std::string& error);

enum class LoadStatus { loaded, absent, refused };
struct LoadResult {
  LoadStatus status = LoadStatus::absent;
  LearningState state;
  std::string message;  ///< why it was refused: names the file and the problem
};

/// Loads the state of `state_dir`. Absent: no file (nor directory). Refused: truncated, corrupt
/// (checksum), newer format version, config_hash != expected_hash, or unreadable (permissions,
/// not a regular file, larger than kMaxStateFileBytes); the file is left untouched. Does not
/// throw StateError: every outcome is in the result.
LoadResult load_state(const std::string& state_dir, std::uint64_t expected_hash);

}  // namespace akfilc::persistence
