// The real akf-ilcd with stderr connected as systemd connects it to the journal: JOURNAL_STREAM
// names the device and inode of the file the daemon's stderr is. Every line then starts with the
// syslog priority journald's stream protocol reads (`<3>` error .. `<7>` debug), so that
// `journalctl -p warning` shows the fault; with JOURNAL_STREAM naming another file (a child whose
// stderr was redirected), the lines stay plain and carry the time. A run of config/default.yaml
// shortened to N = 50 at 500 Hz with an EMCY injected in trial 1 (the daemon exits in Fault, status
// 3) and the loop pinned to a CPU that does not exist (a warning).
#include <cstdlib>
#include <regex>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <gtest/gtest.h>

#include "../daemon_process/process_harness.hpp"

using namespace akfilc;

namespace {

const std::string kDaemon = AKFILC_DAEMON_PATH;

/// JOURNAL_STREAM for the file at `path`: "DEVICE:INODE".
std::string stream_of(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw std::runtime_error("cannot stat " + path);
  return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
}

/// Runs the faulting daemon with JOURNAL_STREAM = `stream(err_file)`; returns its stderr.
std::string run_faulting(const std::string& dir, bool stream_is_stderr) {
  const std::string cfg =
      test::fast_default_config(dir, dir + "/state", 0,
                                {{"emcy: {trial: -1, sample: 10,", "emcy: {trial: 1, sample: 10,"},
                                 {"cpu: -1 ", "cpu: 1023 "},
                                 {"level: info", "level: debug"}});
  const std::string err = dir + "/run.err", other = dir + "/other";
  test::write_text(err, "");
  test::write_text(other, "");
  // The child takes the variable from environ; O_TRUNC on the existing file keeps its inode.
  ::setenv("JOURNAL_STREAM", stream_of(stream_is_stderr ? err : other).c_str(), 1);
  test::Process d({kDaemon, cfg}, dir + "/run.out", err);
  ::unsetenv("JOURNAL_STREAM");
  EXPECT_TRUE(d.started());
  const auto st = d.wait(60.0);
  EXPECT_TRUE(st.exited && st.code == 3) << test::describe(st) << "\n" << d.err();
  return d.err();
}

/// The priority prefix of the first line containing `part`, or "" if that line has none.
std::string priority_of(const std::string& log, const std::string& part) {
  std::istringstream in(log);
  static const std::regex prefix(R"(^<([0-7])>)");
  for (std::string line; std::getline(in, line);) {
    if (line.find(part) == std::string::npos) continue;
    std::smatch m;
    return std::regex_search(line, m, prefix) ? m[1].str() : "";
  }
  return "(no line with '" + part + "')";
}

}  // namespace

TEST(JournalStream, EveryLineCarriesItsPriorityWhenStderrIsTheJournal) {
  const std::string log = run_faulting(test::fresh_dir("journal_stream"), true);
  EXPECT_EQ(priority_of(log, "FAULT in trial 1"), "3") << log;
  EXPECT_EQ(priority_of(log, "CPU affinity 1023 refused"), "4") << log;
  EXPECT_EQ(priority_of(log, "akf-ilcd "), "6") << log;  // the start line
  EXPECT_EQ(priority_of(log, ": trial    0"), "6") << log;
  EXPECT_EQ(priority_of(log, "state Homing"), "7") << log;
  // Every line, not only these: journald would file an unprefixed line as info.
  std::istringstream in(log);
  static const std::regex line_re(R"(^<[0-7]>(trace|debug|info|warning|error|critical): )");
  int lines = 0;
  for (std::string line; std::getline(in, line); ++lines)
    EXPECT_TRUE(std::regex_search(line, line_re)) << "line without a priority: " << line;
  EXPECT_GT(lines, 5);
}

TEST(JournalStream, AnotherFilesStreamLeavesTheLinesPlainWithTheTime) {
  const std::string log = run_faulting(test::fresh_dir("journal_other"), false);
  EXPECT_EQ(priority_of(log, "FAULT in trial 1"), "") << log;
  static const std::regex timed(
      R"((^|\n)[0-9]{2}:[0-9]{2}:[0-9]{2}\.[0-9]{3} error: FAULT in trial 1)");
  EXPECT_TRUE(std::regex_search(log, timed)) << log;
}
