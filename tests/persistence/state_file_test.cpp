// The state file: exact round trip, refusal of every damaged file without touching it, atomic
// replacement under SIGKILL, and errors that name the path.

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

namespace akfilc::persistence {
namespace {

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

Bytes read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A new inode each time: rewriting a truncated file makes ext4 flush it on close
// (auto_da_alloc), which would make the thousand-file tests slow.
void write_bytes(const std::string& path, const std::uint8_t* data, std::size_t size) {
  ::unlink(path.c_str());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  ASSERT_TRUE(out.good()) << path;
}

double from_bits(std::uint64_t b) {
  return std::bit_cast<double>(b);
}

// Bitwise equality: == on doubles would call -0.0 equal to 0.0 and NaN unequal to itself.
::testing::AssertionResult same_bits(const LearningState& a, const LearningState& b) {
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

LearningState awkward_state() {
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

LearningState small_state() {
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
void reseal(Bytes& b) {
  const std::size_t body = b.size() - 4;
  const auto crc = static_cast<std::uint32_t>(crc32_z(0, b.data(), body));
  for (std::size_t i = 0; i < 4; ++i) b[body + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

void put_le(Bytes& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i)
    b[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
}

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

// Random damage of every kind (overwrites, insertions, deletions, resealed or not): the parser
// never crashes and never accepts anything but the original.
TEST(ParseState, RandomDamageNeverCrashesOrPasses) {
  const Bytes good = serialize_state(small_state());
  std::mt19937 rng(7);
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    Bytes b = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < edits; ++k) {
      const std::size_t at = rng() % b.size();
      switch (rng() % 3) {
        case 0:
          b[at] = static_cast<std::uint8_t>(rng());
          break;
        case 1:
          b.insert(b.begin() + static_cast<long>(at), static_cast<std::uint8_t>(rng()));
          break;
        default:
          if (b.size() > 1) b.erase(b.begin() + static_cast<long>(at));
          break;
      }
    }
    if (b == good) continue;
    if (rng() % 2 && b.size() >= 44) {
      put_le(b, 12, b.size(), 8);
      reseal(b);
    }
    LearningState out;
    std::string error;
    if (parse_state(b.data(), b.size(), out, error)) {
      // Resealed damage inside a name or a double is a valid file of other content; it must
      // then decode to what it says, i.e. re-encode to the same bytes.
      ASSERT_EQ(serialize_state(out), b);
      ++accepted;
    } else {
      ASSERT_FALSE(error.empty());
    }
  }
  std::printf("[          ] 20000 damaged inputs, %d resealed ones were well-formed\n", accepted);
}

// The atomic replace: a child saves new states in a loop and is SIGKILLed at random moments;
// after each kill the file is a complete state, the old or a newer one, never refused.
LearningState numbered_state(std::int64_t trial) {
  LearningState s;
  s.config_hash = kHash;
  s.next_trial = trial;
  for (int a = 0; a < 2; ++a) {
    AxisState axis;
    axis.name = a == 0 ? "x" : "y";
    // Sizes vary with the trial, so a torn mix of two states could not even have the right size.
    std::vector<double> u(20000 + static_cast<std::size_t>(trial % 5) * 3000);
    for (std::size_t i = 0; i < u.size(); ++i) {
      u[i] = static_cast<double>(trial) + static_cast<double>(i) * 1e-6 + a;
    }
    axis.put("u", std::move(u));
    axis.put("trial", {static_cast<double>(trial)});
    s.axes.push_back(std::move(axis));
  }
  return s;
}

TEST_F(StateFileTest, SigkillDuringSaveLeavesOldOrNewState) {
  save_state(dir_, numbered_state(0));
  std::mt19937 rng(::testing::UnitTest::GetInstance()->random_seed());
  std::int64_t last = 0;
  int advanced = 0;
  int mid_save = 0;  // kills that left a temporary file: between its creation and the rename
  for (int kill_no = 0; kill_no < 50; ++kill_no) {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0) << std::strerror(errno);
    if (pid == 0) {
      ::close(fds[0]);
      try {
        for (std::int64_t t = last + 1;; ++t) {
          save_state(dir_, numbered_state(t));
          if (::write(fds[1], "s", 1) != 1) ::_exit(4);
        }
      } catch (...) {
        ::_exit(3);
      }
    }
    ::close(fds[1]);
    // Once the child's first save is done it is saving back to back, so a delay spread over
    // about two save durations lands the kill anywhere in write, fsync, rename and dir fsync.
    char c = 0;
    ASSERT_EQ(::read(fds[0], &c, 1), 1) << "the saving child died before its first save";
    ::usleep(static_cast<useconds_t>(rng() % 25000));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ::close(fds[0]);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the saving child failed: status " << status;
    if (fs::exists(state_path(dir_) + ".tmp-" + std::to_string(pid))) ++mid_save;

    const LoadResult r = load_state(dir_, kHash);
    ASSERT_EQ(r.status, LoadStatus::loaded) << "after kill " << kill_no << ": " << r.message;
    ASSERT_GE(r.state.next_trial, last);
    ASSERT_TRUE(same_bits(r.state, numbered_state(r.state.next_trial))) << "after kill " << kill_no;
    if (r.state.next_trial > last) ++advanced;
    last = r.state.next_trial;
  }
  std::printf("[          ] 50 kills, %d mid-save; the state advanced in %d, to trial %lld\n",
              mid_save, advanced, static_cast<long long>(last));
  EXPECT_EQ(advanced, 50);  // each child completed at least one save before its kill

  // The killed children's temporary files are cleaned up by the next save.
  save_state(dir_, numbered_state(last + 1));
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_EQ(e.path().filename(), "learning_state.bin") << "left over: " << e.path();
  }
}

TEST_F(StateFileTest, TemporaryFileOfALiveProcessIsKept) {
  fs::create_directories(dir_);
  const std::string live = state_path(dir_) + ".tmp-" + std::to_string(::getppid());
  const std::string dead = state_path(dir_) + ".tmp-" + [] {
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    ::waitpid(pid, nullptr, 0);
    return std::to_string(pid);
  }();
  write_bytes(live, nullptr, 0);
  write_bytes(dead, nullptr, 0);
  save_state(dir_, small_state());
  EXPECT_TRUE(fs::exists(live));
  EXPECT_FALSE(fs::exists(dead));
}

// Root ignores permission bits, so as root the save runs in a child that gives up root first.
std::string save_error_without_write_permission(const std::string& dir) {
  int fds[2];
  if (::pipe(fds) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(4);
    std::string msg;
    int code = 1;
    try {
      save_state(dir, small_state());
      msg = "no exception";
    } catch (const StateError& e) {
      msg = e.what();
      code = 0;
    } catch (...) {
      msg = "another exception";
    }
    [[maybe_unused]] const ssize_t n = ::write(fds[1], msg.data(), msg.size());
    ::_exit(code);
  }
  ::close(fds[1]);
  std::string msg;
  char buf[512];
  ssize_t n = 0;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) msg.append(buf, static_cast<std::size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 4) return "SKIP";
  return msg;
}

TEST_F(StateFileTest, UnwritableDirectoryThrowsNamingThePath) {
  fs::permissions(root_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                             fs::perms::others_read | fs::perms::others_exec);
  fs::create_directories(dir_);
  save_state(dir_, small_state());  // an old state that must survive the failed save
  const Bytes before = read_bytes(state_path(dir_));
  fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                            fs::perms::group_exec | fs::perms::others_read |
                            fs::perms::others_exec);

  std::string msg = save_error_without_write_permission(dir_);
  if (msg == "SKIP") GTEST_SKIP() << "cannot drop root to uid 65534 here";
  EXPECT_NE(msg.find(dir_), std::string::npos) << msg;
  EXPECT_NE(msg.find("Permission denied"), std::string::npos) << msg;
  EXPECT_EQ(read_bytes(state_path(dir_)), before);

  const std::string sub = dir_ + "/sub";  // a directory that cannot be created
  msg = save_error_without_write_permission(sub);
  EXPECT_NE(msg.find("'" + sub + "'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("Permission denied"), std::string::npos) << msg;
}

TEST_F(StateFileTest, StateDirectoryUnderAFileThrowsNamingThePath) {
  const std::string file = (root_ / "plain-file").string();
  write_bytes(file, nullptr, 0);
  const std::string dir = file + "/state";
  try {
    save_state(dir, small_state());
    FAIL() << "save_state under a regular file must throw";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Not a directory"), std::string::npos) << e.what();
  }
  const LoadResult r = load_state(dir, kHash);
  EXPECT_EQ(r.status, LoadStatus::refused);  // ENOTDIR is not "no state": something is wrong
  EXPECT_NE(r.message.find(dir), std::string::npos) << r.message;
}

TEST_F(StateFileTest, StatePathThatIsADirectoryIsRefused) {
  fs::create_directories(state_path(dir_));
  const LoadResult r = load_state(dir_, kHash);
  EXPECT_EQ(r.status, LoadStatus::refused);
  EXPECT_NE(r.message.find(state_path(dir_)), std::string::npos) << r.message;
}

}  // namespace
}  // namespace akfilc::persistence
