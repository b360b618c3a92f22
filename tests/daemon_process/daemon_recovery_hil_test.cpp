// Recovery by command over a real SocketCAN vcan0 (label hil, run in tools/vcan-vm): akf-ilcd
// with config/vcan.yaml and `trial.on_fault: wait`, akf-ilc-drive-sim as a separate process,
// candump recording the bus, akf-ilc-ctl on loopback DDS.
//  - The drive-sim process is killed (-9): the daemon faults (heartbeat lost), quick-stops, and
//    sends no SYNC while it waits; a new drive-sim process is started and `akf-ilc-ctl
//    reset-fault` brings the drives up again (NMT start of the rebooted nodes): the run goes on
//    and every planned trial is run and persisted exactly once.
//  - An EMCY from a drive, then a bus-off and an error-passive state reported by the CAN
//    controller (error frames on vcan0): each faults with its reason; the reset is refused while
//    the bus is still bus-off / error-passive and accepted once the controller reports it back.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <signal.h>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "hil_checks.hpp"
#include "process_harness.hpp"
#include <akfilc/can/bus.hpp>
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/frame.hpp>
#include <akfilc/can/socketcan_bus.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using test::Process;

namespace {
const char* kInterface = "vcan0";
const char* kMachine = "gantry-vcan";

bool wait_until(const std::function<bool()>& pred, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!pred()) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(seconds))
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

/// The daemon with `trial.on_fault: wait`, its tools on its own DDS domain, candump and the
/// drive simulator, all on vcan0.
class RecoveryRun {
 public:
  RecoveryRun(const std::string& name, int trials, int domain,
              const std::vector<std::string>& sim_flags)
      : dir_(test::fresh_dir(name)), domain_(domain) {
    state_ = dir_ + "/state";
    cfg_ = test::derived_config(
        dir_, "vcan.yaml", "config/vcan.yaml",
        {{"state_dir: out/state-vcan", "state_dir: " + state_},
         {"trials: 50", "trials: " + std::to_string(trials)},
         {"when_done: exit", "when_done: exit\n  on_fault: wait"},
         {"domain_id: 0", "domain_id: " + std::to_string(domain)},
         {"config: dds/loopback.xml", "config: " + test::source_path("config/dds/loopback.xml")},
         // Each fault here is caused on purpose: a VM stall of the drives' heartbeat past the
         // shipped 0.25 s must not add one. A killed drive process is still seen within 1 s.
         {"heartbeat_timeout: 0.25", "heartbeat_timeout: 1.0"}});
    std::filesystem::create_directories(AKFILC_ARTIFACT_DIR);
    dump_ = std::string(AKFILC_ARTIFACT_DIR) + "/candump-" + name + ".log";
    log_ = std::string(AKFILC_ARTIFACT_DIR) + "/akf-ilcd-" + name + ".log";
    candump_ =
        std::make_unique<Process>(test::candump_command(kInterface), dump_, dir_ + "/candump.err");
    start_sim(sim_flags, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the drives are on the bus
    daemon_ = std::make_unique<Process>(std::vector<std::string>{AKFILC_DAEMON_PATH, cfg_},
                                        dir_ + "/akf-ilcd.out", log_);
  }
  ~RecoveryRun() {
    if (sim_) sim_->signal(SIGTERM);
    if (candump_) candump_->signal(SIGINT);
  }

  void start_sim(const std::vector<std::string>& flags, int first_trial) {
    std::vector<std::string> args{AKFILC_DRIVE_SIM_PATH, test::source_path("config/drive-sim.yaml"),
                                  "--interface",         kInterface,
                                  "--first-trial",       std::to_string(first_trial)};
    args.insert(args.end(), flags.begin(), flags.end());
    sim_ = std::make_unique<Process>(args, dir_ + "/drive-sim-" + std::to_string(++sims_) + ".out",
                                     "");
  }
  Process& sim() { return *sim_; }
  Process& daemon() { return *daemon_; }
  std::string log() const { return test::slurp(log_); }
  std::size_t trials_logged() const { return test::trial_lines(log()).size(); }
  bool wait_log(const std::string& what, std::size_t count, double seconds) const {
    return wait_until([&] { return count_of(log(), what) >= count; }, seconds);
  }

  /// akf-ilc-ctl COMMAND: its exit status (0 accepted, 1 rejected) and what it printed.
  std::pair<int, std::string> ctl(const std::vector<std::string>& command) {
    const std::string out = dir_ + "/ctl-" + std::to_string(++ctls_);
    std::vector<std::string> args{AKFILC_CTL_PATH,
                                  "--domain",
                                  std::to_string(domain_),
                                  "--dds-config",
                                  test::source_path("config/dds/loopback.xml"),
                                  "--machine",
                                  kMachine,
                                  "--timeout",
                                  "10"};
    args.insert(args.end(), command.begin(), command.end());
    Process p(args, out + ".out", out + ".err");
    const auto st = p.wait(30.0);
    return {st.exited ? st.code : -1, p.out() + p.err()};
  }

  /// An error frame from the CAN controller, as the kernel reports it to every socket.
  static void controller_reports(std::uint32_t error_class, std::uint8_t detail = 0) {
    can::SocketCanOptions o;
    o.interface = kInterface;
    can::SocketCanBus bus(o);
    can::Frame e;
    e.error = true;
    e.id = error_class;
    e.dlc = 8;
    e.data[1] = detail;
    ASSERT_FALSE(bus.send(e));
  }

  /// Ends candump and reads its log: what the daemon sent between two events. A frame its socket
  /// dropped could be the one the test looks for: there must be none.
  std::vector<can::Frame> frames() {
    EXPECT_TRUE(test::candump_caught_up(dump_, kInterface)) << "candump never logged its sentinel";
    candump_->signal(SIGINT);
    candump_->wait(10.0);
    const test::CandumpLog log = test::read_candump(dump_);
    EXPECT_EQ(log.dropped, 0U) << "candump's socket dropped frames: the log is incomplete";
    return log.frames;
  }

  const std::string& cfg() const { return cfg_; }
  const std::string& state() const { return state_; }

 private:
  std::string dir_, state_, cfg_, dump_, log_;
  int domain_;
  int sims_ = 0;
  int ctls_ = 0;
  std::unique_ptr<Process> candump_, sim_, daemon_;
};

/// Every trial 0..n-1 logged once, in order, and the state file resumes at n.
void expect_every_trial_once(const RecoveryRun& run, int n) {
  const std::string log = run.log();
  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(n)) << log;
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(lines[static_cast<std::size_t>(i)].trial, i) << log;
    // Not learned only for its own missing samples (the TCG VM on a loaded host misses ticks),
    // never because of the fault or the reset.
    if (!lines[static_cast<std::size_t>(i)].learned) {
      EXPECT_NE(log.find("trial " + std::to_string(i) + " had too many missing or rejected"),
                std::string::npos)
          << "trial " << i << " not learned for another reason\n"
          << log;
    }
  }
  const auto loaded = persistence::load_state(
      run.state(), daemon::learning_hash(daemon::load_daemon_config(run.cfg())));
  ASSERT_EQ(loaded.status, persistence::LoadStatus::loaded) << loaded.message;
  EXPECT_EQ(loaded.state.next_trial, n);
}

constexpr std::uint32_t kNmt = 0x000;
constexpr std::uint32_t kSync = 0x080;

}  // namespace

TEST(RecoveryOverVcan, AKilledDriveProcessFaultsAndARestartedOneGoesOnAfterResetFault) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  constexpr int kTrials = 5;
  RecoveryRun run("recovery-kill", kTrials, 152, {});
  ASSERT_TRUE(run.sim().started() && run.daemon().started());
  ASSERT_TRUE(wait_until([&] { return run.trials_logged() >= 2; }, 90.0)) << run.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));  // into trial 2 (2 s at 100 Hz)
  run.sim().kill9();
  ASSERT_TRUE(run.wait_log("FAULT", 1, 10.0)) << run.log();
  EXPECT_NE(run.log().find("drive heartbeat lost"), std::string::npos) << run.log();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_TRUE(run.daemon().running()) << "on_fault: wait keeps the daemon up\n" << run.log();
  const auto refused_while_running = run.ctl({"start", "3"});
  EXPECT_EQ(refused_while_running.first, 1) << refused_while_running.second;

  // A new drive process: its nodes boot (boot-up heartbeat, pre-operational). The trials done by
  // now depend on how fast the machine found the loss; those left run after the reset.
  const std::size_t done_before_reset = run.trials_logged();
  ASSERT_LT(done_before_reset, static_cast<std::size_t>(kTrials)) << run.log();
  run.start_sim({}, static_cast<int>(done_before_reset));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto reset = run.ctl({"reset-fault"});
  EXPECT_EQ(reset.first, 0) << reset.second;
  const auto st = run.daemon().wait(120.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << run.log();
  EXPECT_NE(run.log().find("fault reset by command (drive heartbeat lost)"), std::string::npos)
      << run.log();
  expect_every_trial_once(run, kTrials);

  // On the bus: after the quick stop, no SYNC until the reset's NMT start; then SYNC again.
  const auto frames = run.frames();
  const auto quick_stop = std::find_if(frames.begin(), frames.end(), [](const can::Frame& f) {
    return !f.error && f.id == 0x201 && f.dlc >= 2 && f.data[0] == 0x02 && f.data[1] == 0x00;
  });
  ASSERT_NE(quick_stop, frames.end()) << "no quick stop on the bus";
  const auto nmt = std::find_if(quick_stop, frames.end(),
                                [](const can::Frame& f) { return !f.error && f.id == kNmt; });
  ASSERT_NE(nmt, frames.end()) << "no NMT start after the reset";
  const auto syncs_in_fault =
      std::count_if(quick_stop, nmt, [](const can::Frame& f) { return !f.error && f.id == kSync; });
  const auto syncs_after = std::count_if(
      nmt, frames.end(), [](const can::Frame& f) { return !f.error && f.id == kSync; });
  const double waited =
      std::chrono::duration<double>(*nmt->timestamp - *quick_stop->timestamp).count();
  std::printf("in Fault for %.2f s: %ld SYNC; after the reset: %ld SYNC\n", waited,
              static_cast<long>(syncs_in_fault), static_cast<long>(syncs_after));
  EXPECT_EQ(syncs_in_fault, 0) << "the drives stepped while the daemon was in Fault";
  // The trials left ran (expect_every_trial_once, counted by the daemon): on the bus, the drives
  // step again after the reset. Not a count: a tick a stalled VM overran sends no SYNC.
  EXPECT_GT(syncs_after, 0) << "no SYNC after the reset";
}

TEST(RecoveryOverVcan, EmcyBusOffAndErrorPassiveEachFaultAndAreResetByCommand) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  constexpr int kTrials = 4;
  // The EMCY (error code 0x2310, over-current) in trial 1 at sample 50, from node 1.
  RecoveryRun run("recovery-bus", kTrials, 153,
                  {"--emcy-trial", "1", "--emcy-sample", "50", "--emcy-code", "8976"});
  ASSERT_TRUE(run.sim().started() && run.daemon().started());
  ASSERT_TRUE(run.wait_log("FAULT", 1, 90.0)) << run.log();
  EXPECT_NE(run.log().find("EMCY from a drive on axis X (error code 0x2310)"), std::string::npos)
      << run.log();
  auto r = run.ctl({"reset-fault"});
  EXPECT_EQ(r.first, 0) << r.second;

  // Bus-off in trial 2: refused until the controller is back (CAN_ERR_RESTARTED).
  ASSERT_TRUE(wait_until([&] { return run.trials_logged() >= 2; }, 60.0)) << run.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  RecoveryRun::controller_reports(can::error_class::kBusOff);
  ASSERT_TRUE(run.wait_log("FAULT", 2, 10.0)) << run.log();
  EXPECT_NE(run.log().find("CAN bus off"), std::string::npos) << run.log();
  r = run.ctl({"reset-fault"});
  EXPECT_EQ(r.first, 1) << "refused while bus-off: " << r.second;
  EXPECT_NE(r.second.find("bus-off"), std::string::npos) << r.second;
  RecoveryRun::controller_reports(can::error_class::kRestarted);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  r = run.ctl({"reset-fault"});
  EXPECT_EQ(r.first, 0) << r.second;

  // Error-passive in trial 3, then back to error-active.
  ASSERT_TRUE(wait_until([&] { return run.trials_logged() >= 3; }, 60.0)) << run.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  RecoveryRun::controller_reports(can::error_class::kController, can::controller_error::kTxPassive);
  ASSERT_TRUE(run.wait_log("FAULT", 3, 10.0)) << run.log();
  EXPECT_NE(run.log().find("CAN bus error-passive"), std::string::npos) << run.log();
  r = run.ctl({"reset-fault"});
  EXPECT_EQ(r.first, 1) << "refused while error-passive: " << r.second;
  RecoveryRun::controller_reports(can::error_class::kController, can::controller_error::kActive);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  r = run.ctl({"reset-fault"});
  EXPECT_EQ(r.first, 0) << r.second;

  const auto st = run.daemon().wait(120.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << run.log();
  EXPECT_EQ(count_of(run.log(), "fault reset by command"), 3U) << run.log();
  expect_every_trial_once(run, kTrials);
}
