#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <akfilc/dds/convergence_plot.hpp>

namespace akfilc::dds {

void ConvergenceLog::add(const std::string& machine_id, const std::string& axis, std::int64_t trial,
                         double mae) {
  auto& runs = by_axis_[{machine_id, axis}].runs;
  if (runs.empty() || (!runs.back().points.empty() && trial < runs.back().points.back().first)) {
    ConvergenceSeries s;
    s.label = machine_id + " " + axis;
    if (!runs.empty()) s.label += " (run " + std::to_string(runs.size() + 1) + ")";
    runs.push_back(std::move(s));
  }
  auto& pts = runs.back().points;
  if (!pts.empty() && pts.back().first == trial) {
    pts.back().second = mae;
    return;
  }
  pts.emplace_back(trial, mae);
  ++points_;
}

std::vector<ConvergenceSeries> ConvergenceLog::series() const {
  std::vector<ConvergenceSeries> out;
  for (const auto& [key, r] : by_axis_) out.insert(out.end(), r.runs.begin(), r.runs.end());
  return out;
}

std::vector<int> log_decades(double lo, double hi) {
  int a = static_cast<int>(std::floor(std::log10(lo)));
  int b = static_cast<int>(std::ceil(std::log10(hi)));
  if (b <= a) b = a + 1;
  std::vector<int> d;
  for (int k = a; k <= b; ++k) d.push_back(k);
  return d;
}

std::vector<std::int64_t> linear_ticks(std::int64_t lo, std::int64_t hi, int max_ticks) {
  if (hi < lo) std::swap(lo, hi);
  const std::int64_t span = std::max<std::int64_t>(hi - lo, 1);
  std::int64_t step = 1;
  for (std::int64_t p = 1;; p *= 10) {
    bool found = false;
    for (const std::int64_t m : {1, 2, 5}) {
      if (span / (m * p) + 1 <= max_ticks) {
        step = m * p;
        found = true;
        break;
      }
    }
    if (found) break;
  }
  std::vector<std::int64_t> t;
  std::int64_t first = lo >= 0 ? (lo + step - 1) / step * step : -((-lo) / step * step);
  for (std::int64_t v = first; v <= hi; v += step) t.push_back(v);
  return t;
}

namespace {

std::string xml_escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      case '\'':
        o += "&apos;";
        break;
      default:
        // XML 1.0 forbids most control characters even escaped.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n') o += c;
    }
  }
  return o;
}

// Distinguishable in colour and for colour-blind readers (Okabe-Ito), then dashed repeats.
constexpr const char* kColours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                    "#E69F00", "#56B4E9", "#000000", "#F0E442"};

bool plottable(double v) {
  return std::isfinite(v) && v > 0.0;
}

}  // namespace

namespace {

constexpr double kWidth = 900, kHeight = 540;
constexpr double kLeft = 90, kRight = 230, kTop = 56, kBottom = 64;
constexpr double kPlotW = kWidth - kLeft - kRight, kPlotH = kHeight - kTop - kBottom;

/// The plottable points' extent: MAE (log scale) and trials.
struct Extent {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  std::int64_t tmin = std::numeric_limits<std::int64_t>::max();
  std::int64_t tmax = std::numeric_limits<std::int64_t>::min();
  std::size_t n = 0;
};

Extent extent(const std::vector<ConvergenceSeries>& series) {
  Extent e;
  for (const auto& s : series) {
    for (const auto& [t, v] : s.points) {
      if (!plottable(v)) continue;
      e.lo = std::min(e.lo, v);
      e.hi = std::max(e.hi, v);
      e.tmin = std::min(e.tmin, t);
      e.tmax = std::max(e.tmax, t);
      ++e.n;
    }
  }
  return e;
}

/// Where a point goes: decades on y, trials on x with a little room either side.
struct Axes {
  std::vector<int> dec;
  double ylo = 0, yhi = 1, xlo = 0, xhi = 1;
  std::int64_t tmin = 0, tmax = 0;

  explicit Axes(const Extent& e) : dec(log_decades(e.lo, e.hi)), tmin(e.tmin), tmax(e.tmax) {
    ylo = dec.front();
    yhi = dec.back();
    if (tmax == tmin) {
      --tmin;
      ++tmax;
    }
    // So that the first and last points are not on the frame.
    const double pad = 0.03 * static_cast<double>(tmax - tmin);
    xlo = static_cast<double>(tmin) - pad;
    xhi = static_cast<double>(tmax) + pad;
  }
  double x(double t) const { return kLeft + (t - xlo) / (xhi - xlo) * kPlotW; }
  double y(double v) const { return kTop + (yhi - std::log10(v)) / (yhi - ylo) * kPlotH; }
};

void header(std::ostringstream& o, const std::string& title) {
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kWidth << "\" height=\"" << kHeight
    << "\" viewBox=\"0 0 " << kWidth << ' ' << kHeight
    << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"13\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << kLeft + kPlotW / 2 << "\" y=\"30\" text-anchor=\"middle\" font-size=\"17\" "
    << "font-weight=\"bold\">" << xml_escape(title) << "</text>\n";
}

/// Grid and y ticks: every decade labelled 10^k, the 2..9 multiples as minor ticks.
void y_grid(std::ostringstream& o, const Axes& a) {
  for (std::size_t i = 0; i < a.dec.size(); ++i) {
    const double v = std::pow(10.0, a.dec[i]);
    const double y = a.y(v);
    o << "<line x1=\"" << kLeft << "\" y1=\"" << y << "\" x2=\"" << kLeft + kPlotW << "\" y2=\""
      << y << "\" stroke=\"#ccc\"/>\n"
      << "<line x1=\"" << kLeft - 7 << "\" y1=\"" << y << "\" x2=\"" << kLeft << "\" y2=\"" << y
      << "\" stroke=\"#444\"/>\n"
      << "<text x=\"" << kLeft - 11 << "\" y=\"" << y + 5 << "\" text-anchor=\"end\">10<tspan "
      << "dy=\"-7\" font-size=\"10\">" << a.dec[i] << "</tspan></text>\n";
    if (i + 1 == a.dec.size()) break;
    for (int m = 2; m <= 9; ++m) {
      const double ym = a.y(m * v);
      o << "<line x1=\"" << kLeft << "\" y1=\"" << ym << "\" x2=\"" << kLeft + kPlotW << "\" y2=\""
        << ym << "\" stroke=\"#eee\"/>\n"
        << "<line x1=\"" << kLeft - 4 << "\" y1=\"" << ym << "\" x2=\"" << kLeft << "\" y2=\"" << ym
        << "\" stroke=\"#444\"/>\n";
    }
  }
}

void x_grid(std::ostringstream& o, const Axes& a) {
  for (const std::int64_t t : linear_ticks(a.tmin, a.tmax)) {
    const double x = a.x(static_cast<double>(t));
    o << "<line x1=\"" << x << "\" y1=\"" << kTop << "\" x2=\"" << x << "\" y2=\"" << kTop + kPlotH
      << "\" stroke=\"#eee\"/>\n"
      << "<line x1=\"" << x << "\" y1=\"" << kTop + kPlotH << "\" x2=\"" << x << "\" y2=\""
      << kTop + kPlotH + 7 << "\" stroke=\"#444\"/>\n"
      << "<text x=\"" << x << "\" y=\"" << kTop + kPlotH + 23 << "\" text-anchor=\"middle\">" << t
      << "</text>\n";
  }
}

void frame_and_labels(std::ostringstream& o) {
  o << "<rect x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << kPlotW << "\" height=\""
    << kPlotH << "\" fill=\"none\" stroke=\"#444\"/>\n"
    << "<text x=\"" << kLeft + kPlotW / 2 << "\" y=\"" << kHeight - 16
    << "\" text-anchor=\"middle\">trial</text>\n"
    << "<text transform=\"translate(24," << kTop + kPlotH / 2
    << ") rotate(-90)\" text-anchor=\"middle\">MAE [m] (log scale)</text>\n";
}

/// Series `k`: its line, markers while there are few enough points to tell them apart, and its
/// legend entry. False if it has no plottable point (then it takes no colour).
bool series_line(std::ostringstream& o, const Axes& a, const ConvergenceSeries& s, std::size_t k) {
  const char* colour = kColours[k % std::size(kColours)];
  const bool dashed = k >= std::size(kColours);
  std::size_t shown = 0;
  std::ostringstream pts;
  pts.precision(6);
  for (const auto& [t, v] : s.points) {
    if (!plottable(v)) continue;
    pts << a.x(static_cast<double>(t)) << ',' << a.y(v) << ' ';
    ++shown;
  }
  if (shown == 0) return false;
  o << "<polyline class=\"series\" fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\""
    << (dashed ? " stroke-dasharray=\"6 3\"" : "") << " points=\"" << pts.str() << "\"><title>"
    << xml_escape(s.label) << "</title></polyline>\n";
  if (shown <= 60) {
    for (const auto& [t, v] : s.points) {
      if (!plottable(v)) continue;
      o << "<circle cx=\"" << a.x(static_cast<double>(t)) << "\" cy=\"" << a.y(v)
        << "\" r=\"3\" fill=\"" << colour << "\"/>\n";
    }
  }
  const double ly = kTop + 12 + 22 * static_cast<double>(k);
  o << "<line x1=\"" << kLeft + kPlotW + 18 << "\" y1=\"" << ly << "\" x2=\"" << kLeft + kPlotW + 46
    << "\" y2=\"" << ly << "\" stroke=\"" << colour << "\" stroke-width=\"2\""
    << (dashed ? " stroke-dasharray=\"6 3\"" : "") << "/>\n"
    << "<text class=\"legend\" x=\"" << kLeft + kPlotW + 52 << "\" y=\"" << ly + 4 << "\">"
    << xml_escape(s.label) << "</text>\n";
  return true;
}

}  // namespace

std::string convergence_svg(const std::vector<ConvergenceSeries>& series,
                            const std::string& title) {
  const Extent e = extent(series);
  std::ostringstream o;
  o.precision(6);
  header(o, title);
  if (e.n == 0) {
    o << "<rect x=\"" << kLeft << "\" y=\"" << kTop << "\" width=\"" << kPlotW << "\" height=\""
      << kPlotH << "\" fill=\"none\" stroke=\"#444\"/>\n"
      << "<text x=\"" << kLeft + kPlotW / 2 << "\" y=\"" << kTop + kPlotH / 2
      << "\" text-anchor=\"middle\" fill=\"#666\">no trial status received</text>\n</svg>\n";
    return o.str();
  }
  const Axes a(e);
  o << "<g stroke-width=\"1\">\n";
  y_grid(o, a);
  x_grid(o, a);
  o << "</g>\n";
  frame_and_labels(o);
  std::size_t k = 0;
  for (const auto& s : series) k += series_line(o, a, s, k) ? 1 : 0;
  o << "</svg>\n";
  return o.str();
}

}  // namespace akfilc::dds
