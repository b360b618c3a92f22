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

std::string convergence_svg(const std::vector<ConvergenceSeries>& series,
                            const std::string& title) {
  constexpr double W = 900, H = 540;
  constexpr double left = 90, right = 230, top = 56, bottom = 64;
  const double pw = W - left - right, ph = H - top - bottom;

  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  std::int64_t tmin = std::numeric_limits<std::int64_t>::max();
  std::int64_t tmax = std::numeric_limits<std::int64_t>::min();
  std::size_t n = 0;
  for (const auto& s : series) {
    for (const auto& [t, v] : s.points) {
      if (!plottable(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      tmin = std::min(tmin, t);
      tmax = std::max(tmax, t);
      ++n;
    }
  }

  std::ostringstream o;
  o.precision(6);
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << ' ' << H
    << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\" font-size=\"13\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << left + pw / 2 << "\" y=\"30\" text-anchor=\"middle\" font-size=\"17\" "
    << "font-weight=\"bold\">" << xml_escape(title) << "</text>\n";

  if (n == 0) {
    o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
      << "\" fill=\"none\" stroke=\"#444\"/>\n"
      << "<text x=\"" << left + pw / 2 << "\" y=\"" << top + ph / 2
      << "\" text-anchor=\"middle\" fill=\"#666\">no trial status received</text>\n</svg>\n";
    return o.str();
  }

  const std::vector<int> dec = log_decades(lo, hi);
  const double ylo = dec.front(), yhi = dec.back();
  if (tmax == tmin) {
    --tmin;
    ++tmax;
  }
  // A little room either side, so that the first and last points are not on the frame.
  const double pad = 0.03 * static_cast<double>(tmax - tmin);
  const double xlo = static_cast<double>(tmin) - pad, xhi = static_cast<double>(tmax) + pad;
  const auto X = [&](double t) { return left + (t - xlo) / (xhi - xlo) * pw; };
  const auto Y = [&](double v) { return top + (yhi - std::log10(v)) / (yhi - ylo) * ph; };

  // Grid and y ticks: every decade labelled 10^k, the 2..9 multiples as minor ticks.
  o << "<g stroke-width=\"1\">\n";
  for (std::size_t i = 0; i < dec.size(); ++i) {
    const double v = std::pow(10.0, dec[i]);
    const double y = Y(v);
    o << "<line x1=\"" << left << "\" y1=\"" << y << "\" x2=\"" << left + pw << "\" y2=\"" << y
      << "\" stroke=\"#ccc\"/>\n"
      << "<line x1=\"" << left - 7 << "\" y1=\"" << y << "\" x2=\"" << left << "\" y2=\"" << y
      << "\" stroke=\"#444\"/>\n"
      << "<text x=\"" << left - 11 << "\" y=\"" << y + 5 << "\" text-anchor=\"end\">10<tspan "
      << "dy=\"-7\" font-size=\"10\">" << dec[i] << "</tspan></text>\n";
    if (i + 1 == dec.size()) break;
    for (int m = 2; m <= 9; ++m) {
      const double ym = Y(m * v);
      o << "<line x1=\"" << left << "\" y1=\"" << ym << "\" x2=\"" << left + pw << "\" y2=\"" << ym
        << "\" stroke=\"#eee\"/>\n"
        << "<line x1=\"" << left - 4 << "\" y1=\"" << ym << "\" x2=\"" << left << "\" y2=\"" << ym
        << "\" stroke=\"#444\"/>\n";
    }
  }
  for (const std::int64_t t : linear_ticks(tmin, tmax)) {
    const double x = X(static_cast<double>(t));
    o << "<line x1=\"" << x << "\" y1=\"" << top << "\" x2=\"" << x << "\" y2=\"" << top + ph
      << "\" stroke=\"#eee\"/>\n"
      << "<line x1=\"" << x << "\" y1=\"" << top + ph << "\" x2=\"" << x << "\" y2=\""
      << top + ph + 7 << "\" stroke=\"#444\"/>\n"
      << "<text x=\"" << x << "\" y=\"" << top + ph + 23 << "\" text-anchor=\"middle\">" << t
      << "</text>\n";
  }
  o << "</g>\n"
    << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#444\"/>\n"
    << "<text x=\"" << left + pw / 2 << "\" y=\"" << H - 16
    << "\" text-anchor=\"middle\">trial</text>\n"
    << "<text transform=\"translate(24," << top + ph / 2
    << ") rotate(-90)\" text-anchor=\"middle\">MAE [m] (log scale)</text>\n";

  // The lines, with markers while there are few enough points to tell them apart.
  std::size_t k = 0;
  for (const auto& s : series) {
    const char* colour = kColours[k % std::size(kColours)];
    const bool dashed = k >= std::size(kColours);
    std::size_t shown = 0;
    std::ostringstream pts;
    pts.precision(6);
    for (const auto& [t, v] : s.points) {
      if (!plottable(v)) continue;
      pts << X(static_cast<double>(t)) << ',' << Y(v) << ' ';
      ++shown;
    }
    if (shown == 0) continue;
    o << "<polyline class=\"series\" fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"2\""
      << (dashed ? " stroke-dasharray=\"6 3\"" : "") << " points=\"" << pts.str() << "\"><title>"
      << xml_escape(s.label) << "</title></polyline>\n";
    if (shown <= 60) {
      for (const auto& [t, v] : s.points) {
        if (!plottable(v)) continue;
        o << "<circle cx=\"" << X(static_cast<double>(t)) << "\" cy=\"" << Y(v)
          << "\" r=\"3\" fill=\"" << colour << "\"/>\n";
      }
    }
    const double ly = top + 12 + 22 * static_cast<double>(k);
    o << "<line x1=\"" << left + pw + 18 << "\" y1=\"" << ly << "\" x2=\"" << left + pw + 46
      << "\" y2=\"" << ly << "\" stroke=\"" << colour << "\" stroke-width=\"2\""
      << (dashed ? " stroke-dasharray=\"6 3\"" : "") << "/>\n"
      << "<text class=\"legend\" x=\"" << left + pw + 52 << "\" y=\"" << ly + 4 << "\">"
      << xml_escape(s.label) << "</text>\n";
    ++k;
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace akfilc::dds
