#pragma once
// What the offline experiment writes: CSV for the plotting tool, and the summary table.

#include <string>
#include <vector>

#include <akfilc/experiment/runner.hpp>

namespace akfilc {

/// trials.csv: trial, method, axis, mae, mae_true, rms, max_abs, then the diagnostics and the
/// first coefficients (parameters.csv has all). Text cells are quoted as RFC 4180 says.
void write_trials_csv(const std::string& path, const Scenario& s,
                      const std::vector<MethodRun>& runs);
/// parameters.csv, long format: trial, method, axis, parameter (a1.., b1.., o), planned (the
/// model the next input was planned with), true (the plant of the trial).
void write_parameters_csv(const std::string& path, const Scenario& s,
                          const std::vector<MethodRun>& runs);
/// traces.csv: the final trial of every method, method, axis, k, r, y, y_true, y_filtered, u.
void write_traces_csv(const std::string& path, const Scenario& s,
                      const std::vector<MethodRun>& runs);
/// summary.csv: method, axis, steady-state MAE (mean of the steady-state window), diverged.
void write_summary_csv(const std::string& path, const Scenario& s,
                       const std::vector<MethodRun>& runs);
/// sweep.csv rows for one value of q (header written when `header`).
void append_sweep_csv(const std::string& path, const Scenario& s, double q,
                      const std::vector<MethodRun>& runs, bool header);
/// The table printed at the end: steady-state MAE per method and axis.
std::string summary_table(const Scenario& s, const std::vector<MethodRun>& runs);

}  // namespace akfilc
