// The real akf-ilcd whose state directory cannot be written (issue 15 item 3): a really full
// filesystem (a tmpfs of 256 KiB filled up with a file) and a read-only one (the same tmpfs
// remounted read-only; chmod 500 where the test is not root and may not mount). What an operator
// sees: the failures in the log, STATUS= saying that the learned state is not saved, the summary
// naming the trial the file on disk resumes at, exit status 4; with trial.on_persist_failure:
// pause, the daemon holds at home and goes on by itself once space is freed. Where this process
// may not mount a tmpfs (no CAP_SYS_ADMIN), the full-filesystem tests are skipped saying so.
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <sys/mount.h>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "../service/notify_socket.hpp"
#include "process_harness.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using test::Process;

namespace {

const std::string kDaemon = AKFILC_DAEMON_PATH;

/// A tmpfs of `size` mounted on `dir` for the test's lifetime; `error` says why not.
class Tmpfs {
 public:
  Tmpfs(const std::string& dir, const std::string& size) : dir_(dir), size_(size) {
    test::fs::create_directories(dir);
    if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0) {
      mounted_ = true;
    } else {
      error_ =
          std::string("mount -t tmpfs -o size=") + size + " " + dir + ": " + std::strerror(errno);
    }
  }
  Tmpfs(const Tmpfs&) = delete;
  Tmpfs& operator=(const Tmpfs&) = delete;
  ~Tmpfs() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  bool mounted() const { return mounted_; }
  const std::string& error() const { return error_; }
  /// Remounts it read-only; "" or why not.
  std::string make_read_only() {
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY,
                ("size=" + size_).c_str()) == 0)
      return "";
    return std::string("remount read-only: ") + std::strerror(errno);
  }

 private:
  std::string dir_, size_, error_;
  bool mounted_ = false;
};

/// Writes `path` until the filesystem has no space left; the bytes written.
std::size_t fill_up(const std::string& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return 0;
  const std::vector<char> block(4096, 'x');
  std::size_t total = 0;
  for (;;) {
    const ssize_t n = ::write(fd, block.data(), block.size());
    if (n <= 0) break;
    total += static_cast<std::size_t>(n);
  }
  ::close(fd);
  return total;
}

long next_trial_on_disk(const std::string& cfg, const std::string& state) {
  const auto hash = daemon::learning_hash(daemon::load_daemon_config(cfg));
  const auto loaded = persistence::load_state(state, hash);
  return loaded.status == persistence::LoadStatus::loaded
             ? static_cast<long>(loaded.state.next_trial)
             : -1;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::string statuses(const test::NotifySocket& sock) {
  std::string s;
  for (const auto& m : sock.matching("STATUS=")) s += "  " + m.text + "\n";
  return s;
}

/// A first run of 2 trials that writes the state normally: the file resumes at trial 2.
void first_run(const std::string& dir, const std::string& cfg, const std::string& state) {
  Process d({kDaemon, cfg, "--trials", "2"}, dir + "/run1.out", dir + "/run1.err");
  ASSERT_TRUE(d.started());
  const auto st = d.wait(60.0);
  const std::string log = d.err();
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  EXPECT_TRUE(has(log, "summary: learned state saved in " + persistence::state_path(state) +
                           ": the state on disk resumes at trial 2 (learned up to trial 1)"))
      << log;
  ASSERT_EQ(next_trial_on_disk(cfg, state), 2);
}

/// The second run, 3 more trials on a state directory that cannot be written: what it shows.
void unwritable_run(const std::string& dir, const std::string& cfg, const std::string& state,
                    const std::string& why) {
  test::NotifySocket sock;
  std::unique_ptr<Process> d;
  {
    test::NotifyEnvironment env(sock.path(), 0);
    d = std::make_unique<Process>(std::vector<std::string>{kDaemon, cfg, "--trials", "5"},
                                  dir + "/run2.out", dir + "/run2.err");
  }
  ASSERT_TRUE(d->started());
  const auto st = d->wait(60.0);
  const std::string log = d->err();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the last datagrams arrive
  // Exit 4: the run ended with learning the state file does not hold.
  ASSERT_TRUE(st.exited && st.code == 4) << test::describe(st) << "\n" << log;
  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), 3U) << log;  // trials 2, 3, 4: continue goes on
  EXPECT_TRUE(has(log, "persisting the learned state failed: ")) << log;
  EXPECT_TRUE(has(log, why)) << log;
  EXPECT_TRUE(has(log, "summary: UNSAVED LEARNING: " + persistence::state_path(state) +
                           " could not be written (3 failed writes, the last: "))
      << log;
  EXPECT_TRUE(has(log,
                  "the state on disk resumes at trial 2 (learned up to trial 1); what was "
                  "learned up to trial 4 is lost at exit"))
      << log;
  bool status_says = false;
  for (const auto& m : sock.matching("STATUS=")) {
    status_says = status_says ||
                  (has(m.text, "; LEARNED STATE NOT SAVED (") && has(m.text, why) &&
                   has(m.text, "the state on disk resumes at trial 2 (learned up to trial 1)"));
  }
  EXPECT_TRUE(status_says) << statuses(sock);
  EXPECT_EQ(next_trial_on_disk(cfg, state), 2);  // the file as the first run left it
}

}  // namespace

TEST(DaemonPersist, FullFilesystemIsShownAndTheRunEndsWithStatus4) {
  const std::string dir = test::fresh_dir("persist_full");
  const std::string state = dir + "/state";
  Tmpfs fs(state, "256k");
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a small tmpfs to fill up: " << fs.error();
  const std::string cfg = test::fast_default_config(dir, state, 0);
  ASSERT_NO_FATAL_FAILURE(first_run(dir, cfg, state));
  ASSERT_GT(fill_up(state + "/filler"), 0U);
  ASSERT_NO_FATAL_FAILURE(unwritable_run(dir, cfg, state, "No space left on device"));
}

TEST(DaemonPersist, ReadOnlyStateDirectoryIsShownAndTheRunEndsWithStatus4) {
  const std::string dir = test::fresh_dir("persist_ro");
  const std::string state = dir + "/state";
  // chmod 500 does not stop root: a tmpfs remounted read-only does. Not root: chmod does.
  Tmpfs fs(state, "1m");
  if (!fs.mounted() && ::geteuid() == 0)
    GTEST_SKIP() << "root, but cannot mount a tmpfs to make read-only: " << fs.error();
  const std::string cfg = test::fast_default_config(dir, state, 0);
  ASSERT_NO_FATAL_FAILURE(first_run(dir, cfg, state));
  if (fs.mounted()) {
    const std::string ro = fs.make_read_only();
    if (!ro.empty()) GTEST_SKIP() << ro;
    ASSERT_NO_FATAL_FAILURE(unwritable_run(dir, cfg, state, "Read-only file system"));
  } else {
    test::fs::permissions(state, test::fs::perms::owner_read | test::fs::perms::owner_exec);
    ASSERT_NO_FATAL_FAILURE(unwritable_run(dir, cfg, state, "Permission denied"));
    test::fs::permissions(state, test::fs::perms::owner_all);  // so that it can be removed
  }
}

TEST(DaemonPersist, PauseHoldsAtHomeUntilSpaceIsFreedThenGoesOnByItself) {
  const std::string dir = test::fresh_dir("persist_pause");
  const std::string state = dir + "/state";
  Tmpfs fs(state, "256k");
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a small tmpfs to fill up: " << fs.error();
  const std::string cfg = test::fast_default_config(
      dir, state, 4, {{"on_persist_failure: continue ", "on_persist_failure: pause "}});
  ASSERT_GT(fill_up(state + "/filler"), 0U);
  test::NotifySocket sock;
  std::unique_ptr<Process> d;
  {
    test::NotifyEnvironment env(sock.path(), 0);
    d = std::make_unique<Process>(std::vector<std::string>{kDaemon, cfg}, dir + "/run.out",
                                  dir + "/run.err");
  }
  ASSERT_TRUE(d->started());
  ASSERT_TRUE(test::wait_until([&] { return has(d->err(), "holding at home"); }, 30.0)) << d->err();
  // Trial 0's write failed: the daemon holds at home (Paused; had the write taken longer than
  // the loop's way home, after the trial already started), and STATUS= says why.
  ASSERT_TRUE(test::wait_until(
      [&] {
        for (const auto& m : sock.matching("STATUS="))
          if (has(m.text, "HOLDING AT HOME until the learned state can be written (") &&
              has(m.text, "No space left on device"))
            return true;
        return false;
      },
      30.0))
      << statuses(sock) << d->err();
  // The loop reaches home and its state change is logged by the main thread: both in their time.
  EXPECT_TRUE(test::wait_until([&] { return has(d->err(), "state Paused"); }, 30.0)) << d->err();
  std::this_thread::sleep_for(std::chrono::seconds(2));  // two retries, both failing
  EXPECT_TRUE(d->running()) << d->err();
  const std::size_t held = test::trial_lines(d->err()).size();
  EXPECT_LE(held, 2U) << "trials went on while the state could not be written:\n" << d->err();
  EXPECT_EQ(next_trial_on_disk(cfg, state), -1);

  test::fs::remove(state + "/filler");  // space again: the next retry writes, the trials go on
  const auto st = d->wait(60.0);
  const std::string log = d->err();
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  EXPECT_EQ(test::trial_lines(log).size(), 4U) << log;
  EXPECT_TRUE(has(log, "the learned state is on disk again: the state on disk resumes at trial "))
      << log;
  EXPECT_TRUE(has(log, "summary: learned state saved in " + persistence::state_path(state) +
                           ": the state on disk resumes at trial 4 (learned up to trial 3); "))
      << log;
  EXPECT_EQ(next_trial_on_disk(cfg, state), 4);
}

TEST(DaemonPersist, AStopWhileHeldIsTakenAndTheRunEndsWithStatus4) {
  const std::string dir = test::fresh_dir("persist_pause_stop");
  const std::string state = dir + "/state";
  Tmpfs fs(state, "256k");
  if (!fs.mounted()) GTEST_SKIP() << "cannot mount a small tmpfs to fill up: " << fs.error();
  const std::string cfg = test::fast_default_config(
      dir, state, 4, {{"on_persist_failure: continue ", "on_persist_failure: pause "}});
  ASSERT_GT(fill_up(state + "/filler"), 0U);
  Process d({kDaemon, cfg}, dir + "/run.out", dir + "/run.err");
  ASSERT_TRUE(d.started());
  ASSERT_TRUE(test::wait_until([&] { return has(d.err(), "holding at home"); }, 30.0)) << d.err();
  d.signal(SIGTERM);
  const auto st = d.wait(15.0);
  const std::string log = d.err();
  ASSERT_TRUE(st.exited && st.code == 4) << test::describe(st) << "\n" << log;
  EXPECT_TRUE(has(log, "state Stopped")) << log;
  EXPECT_TRUE(has(log, "summary: UNSAVED LEARNING: ")) << log;
  EXPECT_TRUE(has(log, "no learned state on disk (a restart starts at trial 0)")) << log;
}
