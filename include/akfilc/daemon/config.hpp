#pragma once
// The daemon's configuration (akf-ilcd, one YAML file): the machine and the run. Loaded with
// strict validation: unknown keys, wrong types, out-of-range values and inconsistent settings
// are ConfigErrors naming the file, line and key (exit status 2 in akf-ilcd).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <akfilc/drive/commissioning.hpp>
#include <akfilc/drive/homing.hpp>
#include <akfilc/estimation/parameter_filter.hpp>
#include <akfilc/estimation/predictor.hpp>
#include <akfilc/estimation/state_filter.hpp>
#include <akfilc/learning/diagnostics.hpp>
#include <akfilc/learning/error_source.hpp>
#include <akfilc/learning/solver.hpp>
#include <akfilc/learning/within_trial.hpp>
#include <akfilc/lifted/arx_model.hpp>
#include <akfilc/reference/reference.hpp>
#include <akfilc/simulation/drive_sim_config.hpp>

namespace akfilc::daemon {

/// What RPDO1's command is (docs/configuration.md, axes[].mode): the target position of the
/// drive's servo loop (csp, 0x6060 = 8) or the plant's raw input (0x2000, 0x6060 = -1).
enum class DriveMode : std::int8_t {
  raw = can::canopen::kModeDriveCommand,
  csp = can::canopen::kModeCsp,
};
std::string_view to_string(DriveMode m) noexcept;

struct AxisConfig {
  std::string name = "X";
  unsigned node = 1;                 ///< CANopen node id, unique
  DriveMode mode = DriveMode::raw;   ///< the default depends on the backend (config_axes.cpp)
  double position_step = 1e-6;       ///< metres per encoder count
  double command_step = 1e-5;        ///< drive-command units per count
  double u_max = 1e3;                ///< input saturation |u| <= u_max (clamped and counted)
  double following_error_max = 0.3;  ///< |r - y| above this: quick stop, Fault [m]
  double max_step = 0.01;  ///< a position change beyond this in one sample is impossible [m]
  double x0 = 0.0;         ///< homed position [m]
  ArxModel nominal;        ///< the controller's model (orders na, nb and coefficients)
  drive::ExpectedIdentity identity;  ///< checked against the drive's 0x1018 at bring-up
  std::vector<drive::SdoWrite> sdo;  ///< drive-specific writes at bring-up, each read back
  std::string eds;  ///< the drive's EDS (CiA 306), absolute; empty: none to check against
  drive::HomingConfig homing{};  ///< before each trial: the edge, or CiA 402 homing by method
  /// The within-trial correction: learning.within_trial, or the axis's own block over it.
  WithinTrialConfig within_trial;
};

enum class BusBackend { socketcan, simulated };

struct BusConfig {
  BusBackend backend = BusBackend::simulated;
  std::string interface = "can0";   ///< socketcan only
  double heartbeat_timeout = 0.25;  ///< s without a heartbeat: the drive is lost
  double bring_up_timeout = 5.0;    ///< s to commission the drives and reach Operation enabled
  double heartbeat_period = 0.1;    ///< s, written to each drive's heartbeat producer 0x1017
  double sdo_timeout = 0.2;         ///< s per SDO attempt at bring-up
  int sdo_retries = 2;              ///< SDO attempts after the first
  /// simulated only: the in-process drives (plants from a scenario, the daemon's node ids and
  /// scales, faults); built by the loader so that the daemon can start them directly. Plain
  /// data: the simulator itself is assembled by akf-ilcd. No axes with socketcan.
  drive::DriveSimConfig simulation;
};

struct TrialConfig {
  int samples = 200;                     ///< N
  double period = 0.01;                  ///< Ts [s] (100 Hz); down to 1 ms
  std::string reference_name = "paper";  ///< "paper" or the CSV file
  Reference reference;                   ///< (N + 1) x axes
  int trials = 50;                       ///< 0: run until stopped
  double max_bad_fraction = 0.05;  ///< a trial with more rejected/missing samples is not learned
  double learning_timeout =
      1.0;  ///< s the loop waits at home for the next input before counting it late
  /// After the planned trials: exit (the process ends, status 0) or idle (the drives stay
  /// enabled at home and the daemon waits for a start command over DDS).
  enum class WhenDone { exit, idle } when_done = WhenDone::exit;
  /// false: after bring-up the drives wait enabled at home (Idle) for a start command; a service
  /// must not set a machine in motion because it (re)started.
  bool autostart = true;
  /// In Fault (drives quick-stopped and disabled): exit (status 3; a service manager restarts
  /// the daemon) or wait for an operator's reset-fault or stop over DDS (needs dds.enabled).
  enum class OnFault { exit, wait } on_fault = OnFault::exit;
  /// A write of the learned state failed: continue (the trials go on, the failure is counted
  /// and shown) or pause (hold at home, retrying, until the state is written; then go on).
  enum class OnPersistFailure { cont, pause } on_persist_failure = OnPersistFailure::cont;
};

struct LearningConfig {
  Weights weights;
  SolverKind solver = SolverKind::riccati;
  PredictorKind predictor = PredictorKind::automatic;
  ErrorSource error_source = ErrorSource::measured;
  double min_update_fraction = 0.25;
  ParameterFilterConfig filter;
  StateFilterConfig state_filter;
  PredictorConfig predictor_config;
  DivergenceConfig divergence;
  WithinTrialConfig within_trial;  ///< every axis's, unless the axis has its own block
};

struct RealtimeConfig {
  int priority = 80;        ///< SCHED_FIFO priority where permitted (1..99)
  int cpu = -1;             ///< CPU affinity of the loop thread; -1: any
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE)
};

struct LoggingConfig {
  std::string level = "info";  ///< trace, debug, info, warn, error
};

/// Status and commands over DDS (Eclipse Cyclone DDS; src/dds, src/ops).
struct DdsConfig {
  bool enabled = false;
  int domain_id = 0;          ///< 0..232
  std::string config_file;    ///< Cyclone XML (absolute after loading); empty: Cyclone's defaults
  bool traces = true;         ///< publish each trial's r, y, u, e per axis
  double stats_period = 1.0;  ///< s between loop-statistics samples
};

struct DaemonConfig {
  std::string file;  ///< where it was loaded from
  std::string machine_id = "gantry-1";
  std::vector<AxisConfig> axes;
  BusConfig bus;
  TrialConfig trial;
  LearningConfig learning;
  RealtimeConfig realtime;
  std::string state_dir = "/var/lib/akf-ilc";
  LoggingConfig logging;
  DdsConfig dds;
};

/// The value an example configuration gives where a site must measure its own (see
/// config/hardware-example.yaml): "MEASURE <what to measure>". The loader refuses the file and
/// lists every one.
inline constexpr std::string_view kPlaceholder = "MEASURE";

/// Loads and validates. Throws ConfigError (file, line, key) for every problem, ReferenceError
/// for a bad reference CSV.
DaemonConfig load_daemon_config(const std::string& path);

/// drive::gain_lifetime of the simulated bus: a run that reaches it has lost control authority
/// and ends in a divergence fault, as a worn-out tool should. {-1, ""}: no simulated axis wears
/// (or the backend is SocketCAN).
using GainLifetime = drive::GainLifetime;
GainLifetime simulated_gain_lifetime(const DaemonConfig& config);

/// A hash of everything that the learned state depends on (axes, orders, nominal models,
/// scales, N, period, the reference samples, the learning settings); not of what can change
/// between runs without invalidating it (trial count, state directory, logging, real time,
/// bus interface names, machine id).
std::uint64_t learning_hash(const DaemonConfig& config);

/// The lowest and highest position of axis j's trials (its reference and x0), in counts of
/// 0x6064: what the drive's software position limits 0x607D must leave free.
std::array<std::int32_t, 2> axis_travel(const DaemonConfig& config, std::size_t j);

}  // namespace akfilc::daemon
