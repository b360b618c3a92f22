// The state file: exact round trip, and refusal of every damaged file without touching it.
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

#include "state_file_support.hpp"
#include <akfilc/persistence/state_file.hpp>

namespace akfilc::persistence {
namespace {

using namespace akfilc::persistence::state_file_test;

TEST_F(StateFileTest, RoundTripIsBitExact) {
  const LearningState s = awkward_state();
  save_state(dir_, s);
  const LoadResult r = load_state(dir_, kHash);
  ASSERT_EQ(r.status, LoadStatus::loaded) << r.message;
  EXPECT_TRUE(same_bits(r.state, s));
  EXPECT_TRUE(r.message.empty());
  // Saving what was loaded gives the same bytes: nothing is normalised on the way.
  const Bytes first = read_bytes(state_path(dir_));
  save_state(dir_, r.state);
  EXPECT_EQ(read_bytes(state_path(dir_)), first);
}

TEST_F(StateFileTest, RoundTripOfAnEmptyState) {
  LearningState s;
  s.config_hash = 0;
  save_state(dir_, s);
  const LoadResult r = load_state(dir_, 0);
  ASSERT_EQ(r.status, LoadStatus::loaded) << r.message;
  EXPECT_TRUE(same_bits(r.state, s));
}

TEST_F(StateFileTest, SerializeAndParseAgreeWithTheFile) {
  const LearningState s = small_state();
  const Bytes b = serialize_state(s);
  save_state(dir_, s);
  EXPECT_EQ(read_bytes(state_path(dir_)), b);
  LearningState out;
  std::string error;
  ASSERT_TRUE(parse_state(b.data(), b.size(), out, error)) << error;
  EXPECT_TRUE(same_bits(out, s));
  // 40 header + x(4+1+4 + u:4+1+8+24 + e:4+1+8) + y(4+1+4 + P:4+1+8+8) + 4 crc
  EXPECT_EQ(b.size(), 40u + 59u + 30u + 4u);
}

TEST(AxisState, PutReplacesAndGetNamesWhatIsMissing) {
  AxisState a;
  a.name = "x";
  a.put("u", {1.0});
  a.put("u", {2.0, 3.0});
  a.put("P", {4.0});
  ASSERT_EQ(a.arrays.size(), 2u);
  EXPECT_EQ(a.get("u"), (std::vector<double>{2.0, 3.0}));
  EXPECT_EQ(a.get("P"), (std::vector<double>{4.0}));
  try {
    a.get("theta");
    FAIL() << "get of a missing key must throw";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("'theta'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'x'"), std::string::npos) << e.what();
  }
}

TEST_F(StateFileTest, AbsentDirectoryAndAbsentFileAreAbsent) {
  LoadResult r = load_state((root_ / "no" / "such" / "dir").string(), kHash);
  EXPECT_EQ(r.status, LoadStatus::absent) << r.message;
  fs::create_directories(dir_);
  r = load_state(dir_, kHash);
  EXPECT_EQ(r.status, LoadStatus::absent) << r.message;
}

TEST_F(StateFileTest, LeftoverTemporaryFileIsNotTheState) {
  // A writer killed after writing its temporary file completely, before the rename.
  fs::create_directories(dir_);
  const Bytes good = serialize_state(small_state());
  write_bytes(state_path(dir_) + ".tmp-999999", good.data(), good.size());
  EXPECT_EQ(load_state(dir_, kHash).status, LoadStatus::absent);
}

TEST_F(StateFileTest, SaveCreatesMissingDirectories) {
  const std::string deep = (root_ / "a" / "b" / "c").string();
  save_state(deep + "/", small_state());
  const LoadResult r = load_state(deep, kHash);
  ASSERT_EQ(r.status, LoadStatus::loaded) << r.message;
  EXPECT_TRUE(same_bits(r.state, small_state()));
}

// Every proper prefix of a file, including the empty file, is refused, and stays as it was.
TEST_F(StateFileTest, EveryTruncationIsRefusedAndLeftUntouched) {
  fs::create_directories(dir_);
  const Bytes full = serialize_state(small_state());
  const std::string path = state_path(dir_);
  for (std::size_t len = 0; len < full.size(); ++len) {
    write_bytes(path, full.data(), len);
    const LoadResult r = load_state(dir_, kHash);
    ASSERT_EQ(r.status, LoadStatus::refused) << "prefix of " << len << " bytes";
    ASSERT_NE(r.message.find(path), std::string::npos) << r.message;
    ASSERT_NE(r.message.find("truncated"), std::string::npos) << len << ": " << r.message;
    ASSERT_EQ(read_bytes(path), Bytes(full.begin(), full.begin() + static_cast<long>(len)));
    ASSERT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
  }
  RecordProperty("truncations", static_cast<int>(full.size()));
  std::printf("[          ] %zu truncations refused\n", full.size());
}

// CRC-32 detects every single-bit error, and the fields before the checksummed body (magic,
// version, length) are checked on their own, so no single flip anywhere can be accepted.
TEST_F(StateFileTest, EverySingleBitFlipIsRefusedAndLeftUntouched) {
  fs::create_directories(dir_);
  const Bytes full = serialize_state(small_state());
  const std::string path = state_path(dir_);
  for (std::size_t bit = 0; bit < 8 * full.size(); ++bit) {
    Bytes flipped = full;
    flipped[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    write_bytes(path, flipped.data(), flipped.size());
    const LoadResult r = load_state(dir_, kHash);
    ASSERT_EQ(r.status, LoadStatus::refused) << "bit " << bit << " of byte " << bit / 8;
    ASSERT_NE(r.message.find(path), std::string::npos) << r.message;
    ASSERT_EQ(read_bytes(path), flipped);
  }
  std::printf("[          ] %zu bit flips refused\n", 8 * full.size());
}

TEST_F(StateFileTest, TrailingBytesAreRefused) {
  fs::create_directories(dir_);
  Bytes b = serialize_state(small_state());
  b.push_back(0);
  write_bytes(state_path(dir_), b.data(), b.size());
  const LoadResult r = load_state(dir_, kHash);
  ASSERT_EQ(r.status, LoadStatus::refused);
  EXPECT_NE(r.message.find("wrong length"), std::string::npos) << r.message;
}

TEST_F(StateFileTest, ForeignFileIsRefusedAsNotAStateFile) {
  fs::create_directories(dir_);
  const std::string text = "x: 1\n";  // e.g. a config file copied to the wrong place
  write_bytes(state_path(dir_), reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  const LoadResult r = load_state(dir_, kHash);
  ASSERT_EQ(r.status, LoadStatus::refused);
  EXPECT_NE(r.message.find("not an akf-ilc state file"), std::string::npos) << r.message;
}

TEST_F(StateFileTest, NewerFormatVersionIsRefusedSayingWhichVersions) {
  fs::create_directories(dir_);
  LearningState s = small_state();
  s.format_version = kStateFormatVersion + 1;
  const Bytes b = serialize_state(s);
  write_bytes(state_path(dir_), b.data(), b.size());
  const LoadResult r = load_state(dir_, kHash);
  ASSERT_EQ(r.status, LoadStatus::refused);
  EXPECT_NE(r.message.find(state_path(dir_)), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("format version " + std::to_string(kStateFormatVersion + 1)),
            std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("reads (version " + std::to_string(kStateFormatVersion) + ")"),
            std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("newer"), std::string::npos) << r.message;
  EXPECT_EQ(read_bytes(state_path(dir_)), b);
}

TEST_F(StateFileTest, NewerVersionWinsOverAnyLayoutChange) {
  // A future version may lay out everything after the version field differently; it must still
  // be reported as newer, not as truncated or corrupt.
  fs::create_directories(dir_);
  Bytes b = serialize_state(small_state());
  b.resize(12);
  put_le(b, 8, 9, 4);
  write_bytes(state_path(dir_), b.data(), b.size());
  const LoadResult r = load_state(dir_, kHash);
  ASSERT_EQ(r.status, LoadStatus::refused);
  EXPECT_NE(r.message.find("format version 9, newer"), std::string::npos) << r.message;
}

TEST_F(StateFileTest, SaveRefusesAVersionItCannotWrite) {
  LearningState s = small_state();
  s.format_version = kStateFormatVersion + 1;
  EXPECT_THROW(save_state(dir_, s), StateError);
  EXPECT_FALSE(fs::exists(state_path(dir_)));
}

TEST_F(StateFileTest, OtherConfigHashIsRefusedNamingBothHashes) {
  save_state(dir_, small_state());
  const Bytes before = read_bytes(state_path(dir_));
  const LoadResult r = load_state(dir_, 0xfedcba9876543210ULL);
  ASSERT_EQ(r.status, LoadStatus::refused);
  EXPECT_NE(r.message.find(state_path(dir_)), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("0x0123456789abcdef"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("0xfedcba9876543210"), std::string::npos) << r.message;
  EXPECT_TRUE(r.state.axes.empty());  // nothing of a refused file leaks into the result
  EXPECT_EQ(read_bytes(state_path(dir_)), before);
}

// Length fields claiming more than the file holds, with a correct checksum and length, so only
// the bounds checks stand between them and a huge allocation (which would throw bad_alloc and
// fail the test).
TEST_F(StateFileTest, UnreasonableLengthFieldsAreRefusedWithoutAllocating) {
  const Bytes good = serialize_state(small_state());
  struct Case {
    std::size_t offset;
    std::uint64_t value;
    int width;
  };
  const std::size_t axis0 = 40;               // axis "x": name length
  const std::size_t arrays0 = axis0 + 4 + 1;  // its array count
  const std::size_t key0 = arrays0 + 4;       // array "u": key length
  const std::size_t count0 = key0 + 4 + 1;    // its element count
  const Case cases[] = {
      {36, 0xFFFFFFFFu, 4},                // 4 billion axes
      {axis0, 0xFFFFFFFFu, 4},             // a 4 GB axis name
      {arrays0, 0xFFFFFFFFu, 4},           // 4 billion arrays
      {key0, 0xFFFFFFFFu, 4},              // a 4 GB key
      {count0, 1000000000000ULL, 8},       // 10^12 doubles
      {count0, 0xFFFFFFFFFFFFFFFFULL, 8},  // count * 8 overflows
      {count0, 0x2000000000000001ULL, 8},  // count * 8 wraps to 8
  };
  for (const Case& c : cases) {
    Bytes b = good;
    put_le(b, c.offset, c.value, c.width);
    reseal(b);
    LearningState out;
    std::string error;
    EXPECT_FALSE(parse_state(b.data(), b.size(), out, error)) << c.offset;
    EXPECT_NE(error.find("corrupt"), std::string::npos) << error;
  }
  // And through load_state, which names the file.
  fs::create_directories(dir_);
  Bytes b = good;
  put_le(b, count0, 1000000000000ULL, 8);
  reseal(b);
  write_bytes(state_path(dir_), b.data(), b.size());
  const LoadResult r = load_state(dir_, kHash);
  ASSERT_EQ(r.status, LoadStatus::refused);
  EXPECT_NE(r.message.find(state_path(dir_)), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("claims more data"), std::string::npos) << r.message;
}

TEST_F(StateFileTest, DuplicateNamesAreRefusedBothWays) {
  LearningState s = small_state();
  s.axes[0].arrays.emplace_back("u", std::vector<double>{1.0});  // bypassing put
  EXPECT_THROW(serialize_state(s), StateError);
  s = small_state();
  s.axes[1].name = "x";
  try {
    save_state(dir_, s);
    FAIL() << "duplicate axis names must not be written";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find(state_path(dir_)), std::string::npos) << e.what();
  }

  // A file with a duplicate key (key "e" renamed to "u", checksum fixed) is refused.
  Bytes b = serialize_state(small_state());
  const std::size_t e_key = 40 + 4 + 1 + 4 + 4 + 1 + 8 + 24 + 4;
  ASSERT_EQ(b[e_key], 'e');
  b[e_key] = 'u';
  reseal(b);
  LearningState out;
  std::string error;
  EXPECT_FALSE(parse_state(b.data(), b.size(), out, error));
  EXPECT_NE(error.find("'u' twice"), std::string::npos) << error;
}

TEST_F(StateFileTest, NegativeNextTrialIsNotWritten) {
  LearningState s = small_state();
  s.next_trial = -1;
  EXPECT_THROW(save_state(dir_, s), StateError);
}

}  // namespace
}  // namespace akfilc::persistence
