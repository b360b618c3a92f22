#include "view.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <sstream>

namespace akfilc::apps::monitor {

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string str(const char* s) {
  return s != nullptr ? std::string(s) : std::string();
}

std::vector<double> values(const dds_sequence_double& seq) {
  return std::vector<double>(seq._buffer, seq._buffer + seq._length);
}

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string clock_text(std::int64_t ns) {
  const std::time_t t = static_cast<std::time_t>(ns / 1000000000LL);
  std::tm tm{};
  localtime_r(&t, &tm);
  char b[32];
  std::snprintf(b, sizeof b, "%02d:%02d:%02d.%03d", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>((ns / 1000000) % 1000));
  return b;
}

std::string fault_text(const StateView& s) {
  if (s.fault.empty()) return "none";
  std::string f = s.fault;
  if (s.fault_axis >= 0) f += " on axis #" + std::to_string(s.fault_axis);
  if (s.emcy != 0) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%04X", s.emcy);
    f += std::string(" EMCY ") + b;
  }
  if (s.fault_value != 0.0) f += " value " + fmt("%.4g", s.fault_value);
  return f;
}

std::string planned_text(const StateView& s) {
  return s.planned < 0 ? std::string("(until stopped)") : "of " + std::to_string(s.planned);
}

std::string unsaved_text(const StateView& s) {
  if (!s.unsaved) return "";
  const std::string on_disk = s.saved_next_trial < 0
                                  ? std::string("none on disk")
                                  : "on disk up to trial " + std::to_string(s.saved_next_trial - 1);
  return std::string(s.persist_hold ? "HOLDING AT HOME, " : "") + "LEARNED STATE NOT SAVED (" +
         on_disk + ", " + std::to_string(s.persist_failures) +
         " failed writes): " + s.persist_error;
}

std::string theta_text(const AxisView& a) {
  std::string t;
  for (std::size_t i = 0; i < a.theta.size(); ++i) {
    if (i > 0) t += "  ";
    t += fmt("%.6g", a.theta[i]);
    if (i < a.theta_std.size()) t += " ±" + fmt("%.2g", a.theta_std[i]);
  }
  return t.empty() ? std::string("-") : t;
}

std::string window_text(const akfilc_dds_LoopWindow& w) {
  std::ostringstream o;
  o << "wake-up p50/p99/max " << fmt("%.0f", w.wakeup_p50_us) << "/" << fmt("%.0f", w.wakeup_p99_us)
    << "/" << fmt("%.0f", w.wakeup_max_us) << " us  exec avg/max " << fmt("%.1f", w.exec_avg_us)
    << "/" << fmt("%.1f", w.exec_max_us) << " us  overruns " << w.overruns << "  missing "
    << w.missing_feedback << "  cycles " << w.cycles;
  return o.str();
}

std::string service_text(const akfilc_dds_ServiceCounters& c) {
  std::ostringstream o;
  o << "commands " << c.commands << " (accepted " << c.accepted << ", invalid "
    << c.rejected_invalid << ", refused " << c.rejected_refused << ", rate-limited "
    << c.rate_limited << ", duplicates " << c.duplicates << "), other machines' " << c.ignored
    << "  samples written " << c.samples_written << ", dropped " << c.samples_dropped
    << ", write errors " << c.write_errors;
  return o.str();
}

}  // namespace akfilc::apps::monitor
