#include "summary.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sys/resource.h>

#include <spdlog/spdlog.h>

#include "log.hpp"
#include <akfilc/estimation/predictor.hpp>
#include <akfilc/persistence/state_file.hpp>
#include <akfilc/reference/csv_field.hpp>
#include <akfilc/service/status.hpp>

namespace akfilc::apps::akfilcd {

namespace {

double cpu_seconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
}

// A wake-up later than a whole period is the machine's doing, and worth a word where it is seen.
void explain_late_wakeup(const runtime::LoopStats& st, double period) {
  const double max_ms = static_cast<double>(st.wakeup.max_ns()) / 1e6;
  if (max_ms < period * 1e3) return;
  spdlog::info(
      "summary: the worst wake-up ({:.1f} ms) came later than a whole period ({:.0f} ms): the "
      "loop thread was not scheduled in time (other load on this CPU, no SCHED_FIFO, or no "
      "isolated CPU: realtime.cpu); p99 says how rare that was. The drives held the last command "
      "for the late samples; {} ticks overran",
      max_ms, period * 1e3, st.overruns.load());
}

void log_loop_summary(const runtime::LoopStats& st, double cycles) {
  spdlog::info(
      "summary: loop {} cycles, wake-up latency p50 {:.0f} us p99 {:.0f} us max {:.0f} us, exec "
      "avg {:.1f} us "
      "max {:.1f} us, overruns {}, missing feedback {}, rejected samples {}, saturations {}, "
      "ticks waiting for learning {}, frames rejected {}, late replies {}",
      st.cycles.load(), st.wakeup.quantile_us(0.5), st.wakeup.quantile_us(0.99),
      st.wakeup.max_ns() / 1e3, st.exec_sum_ns.load() / cycles / 1e3, st.exec_max_ns.load() / 1e3,
      st.overruns.load(), st.missing_feedback.load(), st.rejected_samples.load(),
      st.saturations.load(), st.late_inputs.load(), st.rejected_frames.load(),
      st.late_replies.load());
}

void log_dds_summary(const ops::ServiceCounters& dc) {
  spdlog::info(
      "summary: DDS commands {} (accepted {}, malformed {}, refused {}, rate-limited {}, "
      "duplicates {}), other machines' {} ignored; samples written {}, dropped {}, write "
      "errors {}",
      dc.commands, dc.accepted, dc.rejected_invalid, dc.rejected_refused, dc.rate_limited,
      dc.duplicates, dc.ignored, dc.written, dc.dropped, dc.write_errors);
}

// Where what this run learned stands: on disk, or lost at exit (exit status 4, docs/daemon.md).
void log_persist_summary(const daemon::DaemonConfig& cfg, const daemon::PersistStatus& p) {
  const std::string file = persistence::state_path(cfg.state_dir);
  if (p.unsaved) {
    spdlog::error(
        "summary: UNSAVED LEARNING: {} could not be written ({} failed write{}, the last: {}); "
        "{}; what was learned up to trial {} is lost at exit",
        file, p.failures, p.failures == 1 ? "" : "s", p.last_error, service::on_disk_text(p),
        p.learned_next_trial - 1);
  } else if (p.on_disk_next_trial >= 0) {
    spdlog::info("summary: learned state saved in {}: {}{}", file, service::on_disk_text(p),
                 p.failures > 0 ? fmt::format("; {} write{} had failed before", p.failures,
                                              p.failures == 1 ? "" : "s")
                                : "");
  } else {
    spdlog::info("summary: {}", service::on_disk_text(p));
  }
}

// One machine-readable line for tools (tools/latency-bench, --loopstats). The wake-up histogram
// at its end (upper bin edge in us:count, non-empty bins) lets a tool pool several runs exactly.
void print_loopstats(const runtime::LoopStats& st, double cycles, double cpu_percent) {
  std::printf(
      "LOOPSTATS cycles=%llu p50_us=%.1f p99_us=%.1f max_us=%.1f exec_avg_us=%.2f "
      "exec_max_us=%.2f "
      "overruns=%llu missing=%llu cpu_percent=%.2f wakeup_hist=",
      static_cast<unsigned long long>(st.cycles.load()), st.wakeup.quantile_us(0.5),
      st.wakeup.quantile_us(0.99), static_cast<double>(st.wakeup.max_ns()) / 1e3,
      static_cast<double>(st.exec_sum_ns.load()) / cycles / 1e3,
      static_cast<double>(st.exec_max_ns.load()) / 1e3,
      static_cast<unsigned long long>(st.overruns.load()),
      static_cast<unsigned long long>(st.missing_feedback.load()), cpu_percent);
  runtime::LatencyHistogram::Bins bins{};
  st.wakeup.copy_to(bins);
  const char* sep = "";
  for (std::size_t b = 0; b < bins.size(); ++b) {
    if (bins[b] == 0) continue;
    std::printf("%s%.0f:%llu", sep, runtime::LatencyHistogram::upper_us(b),
                static_cast<unsigned long long>(bins[b]));
    sep = ",";
  }
  std::printf("\n");
  std::fflush(stdout);
}

void write_traces(std::ostream& tr, const daemon::DaemonConfig& cfg,
                  const std::vector<daemon::Controller::Trace>& traces) {
  for (std::size_t j = 0; j < traces.size(); ++j) {
    const auto& x = traces[j];
    for (Eigen::Index k = 0; k < x.y.size(); ++k) {
      // The true position is unknown to the controller: y_true stays empty.
      tr << "akf-ilcd," << csv_field(cfg.axes[j].name) << ',' << k << ',' << x.r(k) << ',' << x.y(k)
         << ",," << x.yf(k) << ',';
      if (k < x.u.size()) tr << x.u(k);
      tr << ',' << x.trial << '\n';
    }
  }
}

}  // namespace

void print_summary(const daemon::DaemonConfig& cfg, const daemon::Controller& ctl,
                   const std::vector<daemon::TrialReport>& reports, const DdsLink* dds,
                   std::chrono::steady_clock::time_point started, bool loopstats) {
  const double cpu_s = cpu_seconds();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const auto& st = ctl.stats();
  const double cycles = static_cast<double>(std::max<std::uint64_t>(1, st.cycles.load()));
  spdlog::info("summary: {} trials reported, state {}, next trial {}", reports.size(),
               daemon::to_string(ctl.state()), ctl.next_trial());
  if (!reports.empty()) spdlog::info("summary: final MAE{}", fmt_mae(reports.back(), cfg));
  log_persist_summary(cfg, ctl.persist_status());
  log_loop_summary(st, cycles);
  explain_late_wakeup(st, cfg.trial.period);
  if (dds != nullptr) log_dds_summary(dds->counters());
  const double cpu_percent = 100.0 * cpu_s / std::max(wall_s, 1e-9);
  spdlog::info(
      "summary: CPU {:.2f} s in {:.1f} s wall ({:.1f} % of one core, including the simulated "
      "drives)",
      cpu_s, wall_s, cpu_percent);
  if (loopstats) print_loopstats(st, cycles, cpu_percent);
}

void write_csv(const std::string& dir, const daemon::DaemonConfig& cfg,
               const std::vector<daemon::TrialReport>& reports,
               const std::vector<daemon::Controller::Trace>& first,
               const std::vector<daemon::Controller::Trace>& last) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  std::ofstream t(fs::path(dir) / "trials.csv");
  t << "trial,method,axis,mae,learned,overruns,solve_ms,predictor,score_hold,score_offset,"
       "score_gain,score_all,score_response,rho\n"
    << std::setprecision(10);
  for (const auto& r : reports) {
    for (std::size_t j = 0; j < r.mae.size(); ++j) {
      t << r.trial << ",akf-ilcd," << csv_field(cfg.axes[j].name) << ',' << r.mae[j] << ','
        << (r.learned ? 1 : 0) << ',' << r.overruns << ',' << r.solve_ms << ','
        << csv_field(j < r.predictor.size() ? r.predictor[j] : "");
      // auto's scores (empty where the trial was not learned from, nan where not scored).
      const std::vector<double> none;
      const auto& s = j < r.axes.size() ? r.axes[j].predictor_scores : none;
      for (std::size_t c = 0; c < static_cast<std::size_t>(Predictor::kCandidates); ++c) {
        t << ',';
        if (c < s.size()) t << s[c];
      }
      t << ',';
      if (j < r.axes.size() && r.learned) t << r.axes[j].rho;
      t << '\n';
    }
  }
  std::ofstream tr(fs::path(dir) / "traces.csv");
  tr << "method,axis,k,r,y,y_true,y_filtered,u,trial\n" << std::setprecision(10);
  const bool first_too = !first.empty() && !last.empty() && first[0].trial != last[0].trial;
  if (first_too) write_traces(tr, cfg, first);
  write_traces(tr, cfg, last);
  spdlog::info("wrote {}/trials.csv and traces.csv", dir);
}

}  // namespace akfilc::apps::akfilcd
