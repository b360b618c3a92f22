// End to end (label dds): two akf-ilcd with different machine ids, akf-ilc-exporter, and the real
// Prometheus server (Debian's prometheus) on 127.0.0.1 with a temporary storage, scraping the
// exporter every second and evaluating the shipped alert rules. Its query API must return the
// daemons' own numbers (trials.csv, their logs), the persistence alert must fire for the machine
// whose state directory cannot be written and for no other, and a stopped daemon must read as
// down.

#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "fleet_harness.hpp"

namespace akfilc::test {
namespace {

constexpr int kDomain = 160;  // tests/fleet: 160..169
constexpr int kTrials = 4;

struct PromSample {
  std::map<std::string, std::string> labels;
  double value = 0.0;
};

/// An instant query of Prometheus' HTTP API; empty when it fails or matches nothing.
std::vector<PromSample> query(int port, const std::string& expr) {
  const HttpReply r = http_get(port, "/api/v1/query?query=" + url_encode(expr));
  std::vector<PromSample> out;
  if (r.status != 200) return out;
  const auto j = nlohmann::json::parse(r.body, nullptr, false);
  if (j.is_discarded() || j.value("status", "") != "success") return out;
  for (const auto& e : j["data"]["result"]) {
    PromSample s;
    for (const auto& [k, v] : e["metric"].items()) s.labels[k] = v.get<std::string>();
    s.value = std::stod(e["value"][1].get<std::string>());
    out.push_back(s);
  }
  return out;
}

/// Polls `expr` until it returns `n` samples all satisfying `ok`.
template <typename Ok>
std::vector<PromSample> query_until(int port, const std::string& expr, std::size_t n, Ok ok,
                                    double timeout_s = 30.0) {
  std::vector<PromSample> got;
  wait_until(
      [&] {
        got = query(port, expr);
        if (got.size() != n) return false;
        for (const auto& s : got) {
          if (!ok(s)) return false;
        }
        return true;
      },
      timeout_s, 0.25);
  return got;
}

std::string describe(const std::vector<PromSample>& v) {
  std::string s;
  for (const auto& x : v) {
    s += "{";
    for (const auto& [k, l] : x.labels) s += k + "=" + l + ",";
    s += "} " + std::to_string(x.value) + "\n";
  }
  return s.empty() ? "(nothing)\n" : s;
}

/// Prometheus on 127.0.0.1:`port`, scraping `target` every second, with the shipped rules.
std::vector<std::string> prometheus_args(const std::string& dir, int port, int target) {
  const std::string cfg = dir + "/prometheus.yml";
  write_text(cfg,
             "global:\n  scrape_interval: 1s\n  evaluation_interval: 1s\n"
             "rule_files:\n  - " +
                 rules_file() +
                 "\n"
                 "scrape_configs:\n  - job_name: akf-ilc\n    static_configs:\n"
                 "      - targets: ['127.0.0.1:" +
                 std::to_string(target) + "']\n");
  return {kPrometheus, "--config.file=" + cfg, "--storage.tsdb.path=" + dir + "/tsdb",
          "--web.listen-address=127.0.0.1:" + std::to_string(port), "--log.level=warn"};
}

/// Prometheus ready on a free port (`port`), or null. The port is free when picked, but a
/// program started beside (another test's exporter on port 0) may take it first: then Prometheus
/// exits, and another port is tried.
std::unique_ptr<Process> start_prometheus(const std::string& dir, int target, int& port) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    port = free_port();
    auto p = std::make_unique<Process>(prometheus_args(dir, port, target), dir + "/prometheus.out",
                                       dir + "/prometheus.err");
    const bool ready = wait_until(
        [&] { return !p->running() || http_get(port, "/-/ready").status == 200; }, 60.0, 0.1);
    if (ready && p->running()) return p;
  }
  return nullptr;
}

TEST(FleetPrometheus, ServesTwoDaemonsValuesAndAlertsThroughARealPrometheus) {
  const std::string dir = fresh_dir("fleet_prometheus");
  Exporter ex(dir, kDomain);
  ASSERT_GT(ex.wait_port(20.0), 0) << ex.log();
  int port = -1;
  const auto prom = start_prometheus(dir, ex.port(), port);
  ASSERT_TRUE(prom) << slurp(dir + "/prometheus.err");

  // fleet-b's state directory is a symlink to nowhere: it starts (no state to load) and every
  // write of its learned state fails.
  const std::string da = fresh_dir("fleet_prometheus_a"), db = fresh_dir("fleet_prometheus_b");
  fs::create_directory_symlink(db + "/nowhere/state", db + "/broken");
  Process a({kDaemon, fleet_config(da, kDomain, "fleet-a", kTrials), "--out", da + "/out"},
            da + "/daemon.out", da + "/daemon.err");
  Process b({kDaemon,
             fleet_config(db, kDomain, "fleet-b", kTrials,
                          {{"state_dir: " + db + "/state", "state_dir: " + db + "/broken"}}),
             "--out", db + "/out"},
            db + "/daemon.out", db + "/daemon.err");
  for (Process* d : {&a, &b}) {
    ASSERT_TRUE(wait_until([&] { return trial_lines(d->err()).size() >= kTrials; }, 60.0, 0.05))
        << d->err();
  }

  const auto last_trial = query_until(port, "akfilc_axis_trial", 4,
                                      [](const PromSample& s) { return s.value == kTrials - 1; });
  ASSERT_EQ(last_trial.size(), 4u) << describe(last_trial) << ex.log();
  const auto up = query(port, "akfilc_up");
  ASSERT_EQ(up.size(), 2u) << describe(up);
  std::set<std::string> ids;
  for (const auto& s : up) {
    ids.insert(s.labels.at("machine_id"));
    EXPECT_EQ(s.value, 1) << describe(up);
  }
  EXPECT_EQ(ids, (std::set<std::string>{"fleet-a", "fleet-b"}));
  const auto counted = query(port, "akfilc_trial_statuses_total");
  ASSERT_EQ(counted.size(), 4u) << describe(counted);
  for (const auto& s : counted) EXPECT_EQ(s.value, kTrials) << describe(counted);
  EXPECT_GE(query(port, "akfilc_axis_theta{machine_id=\"fleet-a\",axis=\"X\"}").size(), 2u);

  // Persistence: fleet-b's failures as its log counts them, and the alert for it alone.
  const auto failed = static_cast<double>(count_of(b.err(), "persisting the learned state failed"));
  ASSERT_GT(failed, 0) << b.err();
  const auto pf = query_until(port, "akfilc_persist_failures_total{machine_id=\"fleet-b\"}", 1,
                              [&](const PromSample& s) { return s.value == failed; });
  EXPECT_EQ(pf.size(), 1u) << describe(pf) << "log: " << failed;
  EXPECT_EQ(query(port, "akfilc_persist_failures_total{machine_id=\"fleet-a\"}").at(0).value, 0);
  const auto alerts =
      query_until(port, "ALERTS{alertname=\"AkfIlcPersistenceFailing\",alertstate=\"firing\"}", 1,
                  [](const PromSample& s) { return s.labels.at("machine_id") == "fleet-b"; });
  EXPECT_EQ(alerts.size(), 1u) << describe(alerts);

  // The daemons stopped: their last values stay, each reads as down.
  for (Process* d : {&a, &b}) d->signal(SIGTERM);
  for (Process* d : {&a, &b}) ASSERT_TRUE(d->wait(30.0).exited) << d->err();
  const auto down =
      query_until(port, "akfilc_up", 2, [](const PromSample& s) { return s.value == 0; });
  EXPECT_EQ(down.size(), 2u) << describe(down);
  for (const auto& [d, machine] : {std::pair{da, "fleet-a"}, std::pair{db, "fleet-b"}}) {
    const auto csv = trials_csv(d + "/out/trials.csv");
    ASSERT_FALSE(csv.empty()) << d;
    for (const CsvTrial& t : csv) {
      if (t.trial != kTrials - 1) continue;
      const auto mae = query(port, std::string("akfilc_axis_mae_meters{machine_id=\"") + machine +
                                       "\",axis=\"" + t.axis + "\"}");
      ASSERT_EQ(mae.size(), 1u) << machine << " " << t.axis;
      EXPECT_NEAR(mae[0].value, t.mae, 1e-9 * t.mae) << machine << " " << t.axis;
    }
  }
}

}  // namespace
}  // namespace akfilc::test
