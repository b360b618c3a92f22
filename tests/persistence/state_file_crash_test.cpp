// The state file under random damage, SIGKILL during a save (atomic replacement), live
// temporary files, and errors that name the path.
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
