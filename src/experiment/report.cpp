#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <akfilc/experiment/report.hpp>
#include <akfilc/learning/learning_bandwidth.hpp>
#include <akfilc/reference/csv_field.hpp>

namespace akfilc {

namespace {

std::ofstream open_csv(const std::string& path, std::ios::openmode mode = std::ios::trunc) {
  std::ofstream out(path, std::ios::out | mode);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << std::setprecision(10);
  return out;
}

void check(std::ofstream& out, const std::string& path) {
  out.flush();
  if (!out) throw std::runtime_error(path + ": write failed");
}

std::string axis_name(const Scenario& s, std::size_t j) {
  return csv_field(s.axes[j].plant.name);
}
std::string axis_name(const Scenario& s, int j) {
  return axis_name(s, static_cast<std::size_t>(j));
}

/// One row per coefficient: its name, the planned model's value and the plant's (each empty
/// where the model or the plant has no such coefficient).
void parameter_rows(std::ofstream& out, const std::string& prefix, const AxisTrialRecord& r) {
  const auto rows = [&](char name, const double* model, int n_model,
                        const std::vector<double>& plant) {
    const int n = std::max(n_model, static_cast<int>(plant.size()));
    for (int j = 0; j < n; ++j) {
      out << prefix << name << j + 1 << ',';
      if (j < n_model) out << model[j];
      out << ',';
      if (j < static_cast<int>(plant.size())) out << plant[static_cast<std::size_t>(j)];
      out << '\n';
    }
  };
  rows('a', r.next.a.data(), r.next.na, r.plant.a);
  rows('b', r.next.b.data(), r.next.nb, r.plant.b);
  out << prefix << "o," << r.next.offset() << ',' << r.plant.offset << '\n';
}

}  // namespace

void write_parameters_csv(const std::string& path, const Scenario& s,
                          const std::vector<MethodRun>& runs) {
  auto out = open_csv(path);
  out << "trial,method,axis,parameter,planned,true\n";
  for (const auto& run : runs) {
    for (const auto& trial : run.trials) {
      for (const auto& r : trial) {
        std::ostringstream prefix;
        prefix << r.trial << ',' << csv_field(to_string(run.method)) << ',' << axis_name(s, r.axis)
               << ',';
        parameter_rows(out, prefix.str(), r);
      }
    }
  }
  check(out, path);
}

void write_trials_csv(const std::string& path, const Scenario& s,
                      const std::vector<MethodRun>& runs) {
  auto out = open_csv(path);
  out << "trial,method,axis,mae,mae_true,rms,max_abs,contraction,monotonic,predictor,"
         "a_hat,b_hat,o_hat,a_true,b_true,o_true,score_hold,score_offset,score_gain,score_all,"
         "score_response,"
         "guarded,wt_gain,wt_active,wt_backoffs,wt_cuts,wt_filtered,rho,wt_structure\n";
  for (const auto& run : runs) {
    for (const auto& trial : run.trials) {
      for (const auto& r : trial) {
        out << r.trial << ',' << csv_field(to_string(run.method)) << ',' << axis_name(s, r.axis)
            << ',' << r.mae << ',' << r.mae_true << ',' << r.rms << ',' << r.max_abs << ','
            << r.contraction << ',' << (r.monotonic ? 1 : 0) << ',' << csv_field(r.predictor) << ','
            << r.a_hat << ',' << r.b_hat << ',' << r.o_hat << ',' << r.a_true << ',' << r.b_true
            << ',' << r.o_true;
        for (double v : r.scores) out << ',' << v;
        out << ',' << r.guarded << ',' << r.wt_gain << ',' << r.wt_active << ',' << r.wt_backoffs
            << ',' << r.wt_cuts << ',' << r.wt_filtered << ',' << r.rho << ',' << r.wt_structure
            << '\n';
      }
    }
  }
  check(out, path);
}

void write_traces_csv(const std::string& path, const Scenario& s,
                      const std::vector<MethodRun>& runs) {
  auto out = open_csv(path);
  out << "method,axis,k,r,y,y_true,y_filtered,u\n";
  for (const auto& run : runs) {
    for (std::size_t j = 0; j < run.final_trace.size(); ++j) {
      const AxisTrace& t = run.final_trace[j];
      for (Eigen::Index k = 0; k < t.r.size(); ++k) {
        out << csv_field(to_string(run.method)) << ',' << axis_name(s, j) << ',' << k << ','
            << t.r(k) << ',' << t.y(k) << ',' << t.y_true(k) << ',' << t.y_filtered(k) << ',';
        if (k < t.u.size()) out << t.u(k);
        out << '\n';
      }
    }
  }
  check(out, path);
}

void write_summary_csv(const std::string& path, const Scenario& s,
                       const std::vector<MethodRun>& runs) {
  auto out = open_csv(path);
  out << "method,axis,steady_mae,steady_from,trials_run,diverged\n";
  for (const auto& run : runs) {
    for (std::size_t j = 0; j < s.axes.size(); ++j) {
      out << csv_field(to_string(run.method)) << ',' << axis_name(s, j) << ','
          << run.steady_mae(static_cast<int>(j), s.steady_from()) << ',' << s.steady_from() << ','
          << run.trials.size() << ',' << (run.diverged ? 1 : 0) << '\n';
    }
  }
  check(out, path);
}

void append_sweep_csv(const std::string& path, const Scenario& s, double q,
                      const std::vector<MethodRun>& runs, bool header) {
  auto out = open_csv(path, header ? std::ios::trunc : std::ios::app);
  if (header) out << "q,method,axis,trial,mae\n";
  for (const auto& run : runs) {
    for (const auto& trial : run.trials) {
      for (const auto& r : trial) {
        out << q << ',' << csv_field(to_string(run.method)) << ',' << axis_name(s, r.axis) << ','
            << r.trial << ',' << r.mae << '\n';
      }
    }
  }
  check(out, path);
}

std::string summary_table(const Scenario& s, const std::vector<MethodRun>& runs) {
  std::ostringstream t;
  const int from = s.steady_from();
  t << "steady-state MAE [m], mean of trials " << from << "-" << s.trials - 1 << " (" << s.name
    << ", q = " << s.weights.q;
  if (s.weights.bandwidth_hz > 0.0) {
    t << ", learning bandwidth " << s.weights.bandwidth_hz << " Hz: rho";
    for (const auto& a : s.axes)
      t << ' ' << a.plant.name << ' '
        << bandwidth_rho(a.nominal, s.weights.q, s.weights.bandwidth_hz, s.period);
    t << ")\n";
  } else {
    t << ", rho = " << s.weights.rho << ")\n";
  }
  t << std::left << std::setw(12) << "method";
  for (const auto& a : s.axes) t << std::right << std::setw(12) << a.plant.name;
  t << "\n";
  char buf[32];
  for (const auto& run : runs) {
    t << std::left << std::setw(12) << to_string(run.method);
    for (std::size_t j = 0; j < s.axes.size(); ++j) {
      std::snprintf(buf, sizeof buf, "%.2e", run.steady_mae(static_cast<int>(j), from));
      t << std::right << std::setw(12) << buf;
    }
    if (run.diverged) {
      t << "   DIVERGED at trial " << run.diverged_trial << " (" << run.diverged_reason << ")";
    }
    t << "\n";
  }
  return t.str();
}

}  // namespace akfilc
