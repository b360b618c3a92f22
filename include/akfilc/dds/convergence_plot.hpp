#pragma once
// akf-ilc-monitor --plot: the convergence chart (MAE per trial on a log scale, one line per
// machine and axis) as a self-contained SVG, written without any plotting dependency.

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace akfilc::dds {

struct ConvergenceSeries {
  std::string label;                                    ///< e.g. "gantry-sim X"
  std::vector<std::pair<std::int64_t, double>> points;  ///< (trial, MAE [m])
};

/// Collects TrialStatus MAEs into series. A trial index that goes back (a reset of learning
/// starts again at trial 0) starts a new series of the same axis, labelled "(run 2)" and so on,
/// so that the chart does not draw the new run over the old one as one zig-zag line. The same
/// trial received again (a late joiner's durable copy) replaces the point.
class ConvergenceLog {
 public:
  void add(const std::string& machine_id, const std::string& axis, std::int64_t trial, double mae);
  std::vector<ConvergenceSeries> series() const;
  std::size_t points() const noexcept { return points_; }

 private:
  struct Runs {
    std::vector<ConvergenceSeries> runs;
  };
  std::map<std::pair<std::string, std::string>, Runs> by_axis_;
  std::size_t points_ = 0;
};

/// The decades 10^k covering [lo, hi] (lo > 0): from floor(log10 lo) to ceil(log10 hi), at least
/// two.
std::vector<int> log_decades(double lo, double hi);

/// Trial-axis ticks: a step of 1, 2 or 5 times a power of ten giving at most `max_ticks` ticks
/// over [lo, hi], starting at the first multiple of the step >= lo.
std::vector<std::int64_t> linear_ticks(std::int64_t lo, std::int64_t hi, int max_ticks = 10);

/// The chart: axes, log-scale y with decade labels and minor ticks, trial ticks on x, one line per
/// series (points with MAE <= 0 or not finite are left out: a log scale cannot show them), a
/// legend and the title. With no points, an empty chart that says so.
std::string convergence_svg(const std::vector<ConvergenceSeries>& series, const std::string& title);

}  // namespace akfilc::dds
