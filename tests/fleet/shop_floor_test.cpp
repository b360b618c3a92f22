// The shop floor in miniature (label dds): eight akf-ilcd with distinct machine ids on one DDS
// domain over loopback and one akf-ilc-exporter. Every machine becomes visible, every trial of
// every machine is counted once (the exporter's count against the daemon's own log), a daemon
// that is stopped and one that is killed read as down, the others stay up. The discovery time
// and the exporter's CPU and memory per machine are recorded (docs/operations.md quotes them);
// they are measurements, not assertions: a busy machine makes them larger, not wrong.

#include <chrono>
#include <cstdio>
#include <memory>

#include "fleet_harness.hpp"

namespace akfilc::test {
namespace {

constexpr int kDomain = 161;
constexpr int kMachines = 8;
constexpr int kTrials = 6;
constexpr int kSteadyScrapes = 5;  // one a second, the daemons idle: the floor's standing cost
using Clock = std::chrono::steady_clock;
using Metrics = std::map<std::string, double>;

std::string machine(int i) {
  return "floor-" + std::to_string(i);
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::optional<double> up(const Metrics& m, int i) {
  return metric(m, "akfilc_up", machine(i));
}

double samples_taken(const Metrics& m) {
  double n = 0;
  for (const char* t : {"state", "trial_status", "loop_stats"})
    n += m.at(std::string("akfilc_exporter_samples_total{topic=\"akfilc/") + t + "\"}");
  return n;
}

/// What the floor cost the exporter with the daemons idle (docs/operations.md measures it with
/// the shipped 2 s trials running).
struct Cost {
  double discovery_max_s = 0, burst_samples = 0, steady_cpu_s = 0, steady_wall_s = 0,
         steady_samples = 0;
  long rss_idle_kb = 0, rss_floor_kb = 0;
  std::size_t series_per_machine = 0, scrape_bytes = 0;
};

void report(const Cost& c, double stopped_s, double killed_s) {
  const double per_machine_kb = static_cast<double>(c.rss_floor_kb - c.rss_idle_kb) / kMachines;
  const double steady_pct = 100.0 * c.steady_cpu_s / c.steady_wall_s / kMachines;
  std::printf(
      "%d machines: visible %.2f s after their start at most; exporter: RSS %ld kB without "
      "machines, %ld kB with them (%.0f kB per machine); idle floor %.3f %% of a core per machine "
      "(%.1f samples/s per machine); %zu series per machine, scrape %zu bytes; down %.2f s after "
      "a stop, %.2f s after kill -9\n",
      kMachines, c.discovery_max_s, c.rss_idle_kb, c.rss_floor_kb, per_machine_kb, steady_pct,
      c.steady_samples / c.steady_wall_s / kMachines, c.series_per_machine, c.scrape_bytes,
      stopped_s, killed_s);
  ::testing::Test::RecordProperty("discovery_max_s", std::to_string(c.discovery_max_s));
  ::testing::Test::RecordProperty("rss_kb_per_machine", std::to_string(per_machine_kb));
  ::testing::Test::RecordProperty("idle_cpu_percent_per_machine", std::to_string(steady_pct));
}

// Every trial's status of every machine: the daemon's own count, none lost, none twice.
void expect_every_status_counted_once(const Metrics& m,
                                      const std::vector<std::unique_ptr<Process>>& d) {
  for (int i = 0; i < kMachines; ++i) {
    const auto own = static_cast<double>(trial_lines(d[i]->err()).size());
    for (const char* axis : {"X", "Y"}) {
      const std::string a = std::string(",axis=\"") + axis + "\"";
      EXPECT_EQ(metric(m, "akfilc_trial_statuses_total", machine(i), a), own) << machine(i) << axis;
      EXPECT_EQ(metric(m, "akfilc_trial_status_repeats_total", machine(i), a), 0.0) << machine(i);
      EXPECT_EQ(metric(m, "akfilc_trial_status_gaps_total", machine(i), a), 0.0) << machine(i);
    }
  }
}

// The standing cost: the daemons idle (loop statistics once a second), a scrape a second.
void measure_the_standing_cost(Exporter& ex, const ProcessCost& burst, Cost& cost) {
  Metrics m;
  const auto t_steady = Clock::now();
  for (int k = 0; k < kSteadyScrapes; ++k) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    m = ex.scrape();
  }
  const ProcessCost steady = process_cost(ex.process().pid());
  cost.steady_wall_s = seconds_since(t_steady);
  cost.steady_cpu_s = steady.cpu_s - burst.cpu_s;
  cost.steady_samples = samples_taken(m) - cost.burst_samples;
  cost.rss_floor_kb = steady.rss_kb;
  cost.series_per_machine = count_of(ex.lines_of(machine(2)), "\n");
  cost.scrape_bytes = http_get(ex.port(), "/metrics").body.size();
}

TEST(FleetShopFloor, EightMachinesSeenCountedOnceAndMarkedDown) {
  const std::string dir = fresh_dir("fleet_floor");
  Exporter ex(dir, kDomain);
  ASSERT_GT(ex.wait_port(20.0), 0) << ex.log();
  ASSERT_TRUE(wait_until([&] { return !ex.scrape().empty(); }, 10.0, 0.05)) << ex.log();
  Cost cost;
  cost.rss_idle_kb = process_cost(ex.process().pid()).rss_kb;

  std::vector<std::unique_ptr<Process>> d;
  std::vector<Clock::time_point> started;
  std::vector<double> seen(kMachines, -1.0);
  for (int i = 0; i < kMachines; ++i) {
    const std::string md = fresh_dir("fleet_floor_" + std::to_string(i));
    started.push_back(Clock::now());
    d.push_back(std::make_unique<Process>(
        std::vector<std::string>{kDaemon, fleet_config(md, kDomain, machine(i), kTrials)},
        md + "/daemon.out", md + "/daemon.err"));
  }
  // Discovery: from each daemon's start until the exporter serves it as up.
  const bool all_seen = wait_until(
      [&] {
        const auto m = ex.scrape();
        bool all = true;
        for (int i = 0; i < kMachines; ++i) {
          if (seen[i] < 0 && up(m, i) == 1.0) seen[i] = seconds_since(started[i]);
          all = all && seen[i] >= 0;
        }
        return all;
      },
      30.0, 0.02);
  ASSERT_TRUE(all_seen) << ex.log();
  for (const double s : seen) cost.discovery_max_s = std::max(cost.discovery_max_s, s);

  for (int i = 0; i < kMachines; ++i) {
    ASSERT_TRUE(wait_until([&] { return trial_lines(d[i]->err()).size() >= kTrials; }, 60.0, 0.05))
        << machine(i) << ":\n"
        << d[i]->err();
  }
  // Until the exporter has every machine's last trial.
  Metrics m;
  const auto final_trial = [&](int i, const char* axis) {
    return metric(m, "akfilc_axis_trial", machine(i), std::string(",axis=\"") + axis + "\"");
  };
  wait_until(
      [&] {
        m = ex.scrape();
        for (int i = 0; i < kMachines; ++i) {
          if (final_trial(i, "X") != kTrials - 1 || final_trial(i, "Y") != kTrials - 1)
            return false;
        }
        return true;
      },
      10.0, 0.05);
  const ProcessCost burst = process_cost(ex.process().pid());
  cost.burst_samples = samples_taken(m);
  expect_every_status_counted_once(m, d);
  EXPECT_EQ(m["akfilc_exporter_machines"], kMachines);
  measure_the_standing_cost(ex, burst, cost);

  // One stopped (SIGTERM: its writers leave), one killed (its lease runs out): both down.
  d[0]->signal(SIGTERM);
  d[1]->kill9();
  const auto t_down = Clock::now();
  double stopped_s = -1, killed_s = -1;
  wait_until(
      [&] {
        m = ex.scrape();
        if (stopped_s < 0 && up(m, 0) == 0.0) stopped_s = seconds_since(t_down);
        if (killed_s < 0 && up(m, 1) == 0.0) killed_s = seconds_since(t_down);
        return stopped_s >= 0 && killed_s >= 0;
      },
      40.0, 0.05);
  EXPECT_EQ(up(m, 0), 0.0) << "stopped daemon\n" << ex.lines_of(machine(0)) << d[0]->err();
  EXPECT_EQ(up(m, 1), 0.0) << "killed daemon\n" << ex.lines_of(machine(1));
  for (int i = 2; i < kMachines; ++i) EXPECT_EQ(up(m, i), 1.0) << machine(i);
  report(cost, stopped_s, killed_s);
  for (int i = 2; i < kMachines; ++i) d[i]->signal(SIGTERM);
  for (int i = 2; i < kMachines; ++i) EXPECT_TRUE(d[i]->wait(30.0).exited) << machine(i);
}

}  // namespace
}  // namespace akfilc::test
