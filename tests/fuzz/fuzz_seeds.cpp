// Writes seed corpora from the project's own encoders, committed under tests/fuzz/corpus/. Run
// it again only when a format changes (tools/fuzz has configured build-fuzz/):
//
//     cmake --build build-fuzz --target fuzz_seeds
//     build-fuzz/tests/fuzz/fuzz_seeds state tests/fuzz/corpus/fuzz_state_file
//     build-fuzz/tests/fuzz/fuzz_seeds canopen tests/fuzz/corpus/fuzz_canopen
//
// (The corpora also hold inputs the fuzzers found, merged in with tools/fuzz --merge-back, and
// regress-* inputs of fixed bugs.)
//
// state: files written by save_state: the daemon's layout for the paper's axes at trial 0 and
// at trial 7 (what the controller persists: each learner's export_state, the parameter
// filter's raw state and the state filter's covariances; N = 200, the default), an empty
// state, an axis without arrays, and one with the doubles that must survive bit for bit (-0.0,
// denormals, infinities, NaN with a payload), an empty array and empty names.
//
// canopen: inputs of fuzz_canopen (its header describes the record format) made of frames from
// canopen::encode: each message type on its own, a bring-up and a few trials' worth of traffic
// between the master and two drives, and frames that must be rejected, one per reason.
#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <akfilc/can/canopen.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/persistence/state_file.hpp>

namespace fs = std::filesystem;
namespace ps = akfilc::persistence;
namespace co = akfilc::can::canopen;

namespace {

fs::path temp_dir() {
  std::string tmpl = (fs::temp_directory_path() / "akfilc-state-seeds-XXXXXX").string();
  if (::mkdtemp(tmpl.data()) == nullptr) {
    std::perror("mkdtemp");
    std::exit(1);
  }
  return tmpl;
}

// The controller's learned_state_for() (src/daemon/controller.cpp), for a configuration text.
ps::LearningState daemon_state(const fs::path& dir, std::int64_t next_trial) {
  const fs::path cfg = dir / "seed.yaml";
  std::FILE* f = std::fopen(cfg.c_str(), "w");
  std::fputs("trial: {samples: 200}\n", f);
  std::fclose(f);
  const akfilc::daemon::DaemonConfig c = akfilc::daemon::load_daemon_config(cfg.string());
  akfilc::LearnerConfig lc;
  lc.weights = c.learning.weights;
  lc.solver = c.learning.solver;
  lc.predictor = c.learning.predictor;
  lc.predictor_config = c.learning.predictor_config;
  lc.divergence = c.learning.divergence;
  ps::LearningState st;
  st.config_hash = akfilc::daemon::learning_hash(c);
  st.next_trial = next_trial;
  for (std::size_t j = 0; j < c.axes.size(); ++j) {
    const auto& a = c.axes[j];
    const Eigen::VectorXd r = c.trial.reference.table().col(static_cast<Eigen::Index>(j));
    akfilc::AxisEstimator est(a.nominal, a.x0, c.learning.filter, c.learning.state_filter);
    akfilc::AxisLearner learner(a.nominal, a.x0, r.tail(c.trial.samples), lc);
    ps::AxisState axis;
    axis.name = a.name;
    for (auto& [key, values] : learner.export_state()) axis.put(key, std::move(values));
    std::vector<double> filter(static_cast<std::size_t>(est.parameter_filter().state_size()));
    est.parameter_filter().write_state(filter.data());
    axis.put("filter", filter);
    axis.put("state_filter", {est.state_filter().qx(), est.state_filter().rx()});
    st.axes.push_back(std::move(axis));
  }
  return st;
}

void write_seed(const fs::path& scratch, const fs::path& out_dir, const std::string& name,
                const ps::LearningState& st) {
  ps::save_state(scratch.string(), st);
  fs::copy_file(ps::state_path(scratch.string()), out_dir / name,
                fs::copy_options::overwrite_existing);
  std::printf("%s: %ju bytes\n", (out_dir / name).c_str(),
              static_cast<std::uintmax_t>(fs::file_size(out_dir / name)));
}

// ---- canopen ----------------------------------------------------------------------------------

// One fuzz_canopen record: flags (bits 0-2 extended, remote, error; bits 3-7 the master action),
// id u16 little-endian, dlc, the data bytes.
class Records {
 public:
  explicit Records(std::uint8_t setup) { bytes_.push_back(setup); }
  Records& frame(const akfilc::can::Frame& f, unsigned action = 0) {
    bytes_.push_back(static_cast<std::uint8_t>((action << 3) | (f.extended ? 1 : 0) |
                                               (f.remote ? 2 : 0) | (f.error ? 4 : 0)));
    bytes_.push_back(static_cast<std::uint8_t>(f.id & 0xFF));
    bytes_.push_back(static_cast<std::uint8_t>((f.id >> 8) & 0xFF));
    bytes_.push_back(f.dlc);
    for (std::size_t i = 0; i < std::min<std::size_t>(f.dlc, 8); ++i) bytes_.push_back(f.data[i]);
    return *this;
  }
  Records& message(const co::Message& m, unsigned action = 0) {
    return frame(co::encode(m), action);
  }
  void write(const fs::path& file) const {
    std::FILE* f = std::fopen(file.c_str(), "wb");
    std::fwrite(bytes_.data(), 1, bytes_.size(), f);
    std::fclose(f);
    std::printf("%s: %zu bytes\n", file.c_str(), bytes_.size());
  }

 private:
  std::vector<std::uint8_t> bytes_;
};

// Actions of fuzz_canopen's act().
enum Action : unsigned {
  kNone = 0,
  kPoll = 4,
  kSync = 8,
  kCommands = 9,
  kTakeFeedback = 10,
  kCheckHeartbeats = 11,
  kQuickStop = 12,
  kDisable = 13,
  kFaultReset = 14,
  kClearFault = 15,
  kHome = 16,
  kAdvance = 17,
};

// Each message type alone (setup 0: one axis, node 1), polled.
void single_message_seeds(const fs::path& dir) {
  const co::NodeId n1(1);
  Records(0).message(co::Nmt{co::NmtCommand::start, std::nullopt}, kPoll).write(dir / "nmt.bin");
  Records(0)
      .message(co::Sync{}, kPoll)
      .message(co::Sync{1}, kPoll)
      .message(co::Sync{240}, kPoll)
      .write(dir / "sync.bin");
  Records(0).message(co::Emcy{n1, 0x2310, 0x01, {1, 2, 3, 4, 5}}, kPoll).write(dir / "emcy.bin");
  Records(0).message(co::Emcy{n1, 0x0000, 0x00, {}}, kPoll).write(dir / "emcy-reset.bin");
  Records(0).message(co::Tpdo1{n1, 0x0237, -42}, kPoll).write(dir / "tpdo1-6.bin");
  Records(0).message(co::Tpdo1{n1, 0x0237, 2147483647, 17}, kPoll).write(dir / "tpdo1-7.bin");
  Records(0).message(co::Rpdo1{n1, 0x000F, -1000}, kPoll).write(dir / "rpdo1.bin");
  Records(0)
      .message(co::Heartbeat{n1, co::NmtState::boot_up})
      .message(co::Heartbeat{n1, co::NmtState::pre_operational})
      .message(co::Heartbeat{n1, co::NmtState::operational})
      .message(co::Heartbeat{n1, co::NmtState::stopped}, kPoll)
      .write(dir / "heartbeat.bin");
}

void canopen_seeds(const fs::path& dir) {
  using akfilc::can::Frame;
  const co::NodeId n1(1);
  const co::NodeId n2(2);
  single_message_seeds(dir);

  // Bring-up and trials with two axes (setup: bring up, 2 axes, error frames delivered): the
  // drives answer each SYNC with TPDO1 echoing counters 1, 2, ...; commands, homing, a late
  // reply, heartbeats going stale, an EMCY fault and its reset.
  Records session(0x01 | 0x02 | (1 << 2));
  session.message(co::Heartbeat{n1, co::NmtState::operational})
      .message(co::Heartbeat{n2, co::NmtState::operational}, kPoll);
  session.message(co::Tpdo1{n1, 0x1237, 0}, kHome).message(co::Tpdo1{n2, 0x1237, 20000}, kSync);
  for (std::uint8_t c = 1; c <= 5; ++c) {
    session.message(co::Tpdo1{n1, 0x1237, 100 * c, c})
        .message(co::Tpdo1{n2, 0x1237, 20000 + 50 * c, c}, kPoll)
        .message(co::Sync{c}, kCommands)
        .message(co::Tpdo1{n1, 0x1237, 100 * c, c}, kTakeFeedback)
        .message(co::Sync{c}, kSync);
  }
  session.message(co::Tpdo1{n1, 0x1237, 0, 1}, kPoll);  // late: answers SYNC 1
  session.message(co::Heartbeat{n1, co::NmtState::operational}, kCheckHeartbeats);
  Frame advance = co::encode(co::Sync{});
  advance.dlc = 1;
  advance.data[0] = 200;  // 2 s: both heartbeats stale
  session.frame(advance, kAdvance).message(co::Sync{}, kCheckHeartbeats);
  session.message(co::Emcy{n2, 0x2310, 0x01, {}}, kPoll).message(co::Sync{}, kQuickStop);
  session.message(co::Sync{}, kClearFault).message(co::Tpdo1{n2, 0x0008, 0}, kFaultReset);
  session.message(co::Heartbeat{n1, co::NmtState::boot_up}, kPoll).message(co::Sync{}, kDisable);
  session.write(dir / "session.bin");

  // A bus-off error frame (CAN_ERR_BUSOFF) and a controller report, then polled.
  Frame busoff;
  busoff.error = true;
  busoff.id = 0x040;
  busoff.dlc = 8;
  Frame warning;
  warning.error = true;
  warning.id = 0x004 | 0x200;
  warning.dlc = 8;
  warning.data[1] = 0x08;
  warning.data[6] = 96;
  Records(0x03).frame(warning, kPoll).frame(busoff, kPoll).write(dir / "error-frames.bin");

  // One frame per reject reason.
  Records bad(0);
  Frame f = co::encode(co::Tpdo1{n1, 0x0237, 5});
  f.id = 0x181 + 0x780;  // unknown_id (0x901: outside 11 bits; and 0x781 below)
  bad.frame(f);
  f.id = 0x781;
  bad.frame(f);
  bad.frame(Frame::standard(0x180, {0, 0, 0, 0, 0, 0}));     // invalid_node_id
  bad.frame(Frame::standard(0x701, {5, 0}));                 // wrong_dlc
  bad.frame(Frame::standard(0x181, {0x37, 0x02, 0, 0}));     // truncated_pdo
  bad.frame(Frame::standard(0x000, {0x03, 0}));              // unknown_nmt_command
  bad.frame(Frame::standard(0x701, {0x06}));                 // unknown_nmt_state
  bad.frame(Frame::extended_id(0x181, {0, 0, 0, 0, 0, 0}));  // extended_frame
  Frame rtr = Frame::standard(0x181);
  rtr.remote = true;
  rtr.dlc = 6;
  bad.frame(rtr);                                                  // remote_frame
  bad.frame(busoff);                                               // error_frame
  bad.frame(Frame::standard(0x181, {0x37, 0x02, 0, 0, 0, 0, 0}));  // bad_sync_counter
  bad.frame(Frame::standard(0x080, {241}), kPoll);
  bad.write(dir / "rejects.bin");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 || (std::string(argv[1]) != "state" && std::string(argv[1]) != "canopen")) {
    std::fprintf(stderr, "usage: %s state|canopen OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out_dir = argv[2];
  fs::create_directories(out_dir);
  if (std::string(argv[1]) == "canopen") {
    canopen_seeds(out_dir);
    return 0;
  }
  const fs::path scratch = temp_dir();

  write_seed(scratch, out_dir, "daemon-paper-trial0.bin", daemon_state(scratch, 0));
  write_seed(scratch, out_dir, "daemon-paper-trial7.bin", daemon_state(scratch, 7));

  ps::LearningState empty;
  write_seed(scratch, out_dir, "empty.bin", empty);

  ps::LearningState bare;
  bare.config_hash = 0x0123456789abcdefULL;
  bare.next_trial = std::numeric_limits<std::int64_t>::max();
  bare.axes.push_back({"X", {}});
  write_seed(scratch, out_dir, "axis-without-arrays.bin", bare);

  ps::LearningState odd;
  odd.config_hash = ~std::uint64_t{0};
  odd.next_trial = 1;
  ps::AxisState a;
  a.name = "Z.axis-1_";
  a.put("special",
        {-0.0, std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::infinity(),
         -std::numeric_limits<double>::infinity(),
         std::bit_cast<double>(std::uint64_t{0x7ff800000000beefULL}),
         std::numeric_limits<double>::max()});
  a.put("empty", {});
  a.put("", {1.0});
  odd.axes.push_back(a);
  odd.axes.push_back({"", {{"u", {0.5, -0.5}}}});
  write_seed(scratch, out_dir, "special-doubles.bin", odd);

  std::error_code ec;
  fs::remove_all(scratch, ec);
  return 0;
}
