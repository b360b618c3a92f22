#pragma once
// cyclictest beside a timing test: the machine's own floor, measured at the same period, priority
// and CPU for the same time as the loop it is compared with, so that both see the same host and
// the same load (a VM's stalls come and go and differ between its CPUs).

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace akfilc::test {

struct Cyclic {
  bool ok = false;
  double p99_us = 0, max_us = 0;
  std::uint64_t samples = 0;  ///< in the histogram's bins (overflows not included)
  std::uint64_t late = 0;     ///< wake-ups at least `late_us` late (overflows included)
  std::string why;
};

/// Reads cyclictest's --histfile (1 us bins up to 10 ms): its p99, its maximum and how many
/// wake-ups came at least `late_us` late (overflows included).
inline Cyclic read_cyclictest_histogram(const std::string& hist, int late_us) {
  Cyclic c;
  std::ifstream in(hist);
  std::vector<std::uint64_t> bins(10000, 0);
  static const std::regex max_re(R"(# Max Latencies:\s*(\d+))");
  static const std::regex over_re(R"(# Histogram Overflows:\s*(\d+))");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, max_re)) c.max_us = std::stod(m[1].str());
    if (std::regex_search(line, m, over_re)) c.late += std::stoull(m[1].str());
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::size_t us = 0;
    std::uint64_t n = 0;
    if (ls >> us >> n && us < bins.size()) {
      bins[us] += n;
      c.samples += n;
      if (us >= static_cast<std::size_t>(late_us)) c.late += n;
    }
  }
  if (c.samples == 0) {
    c.why = "cyclictest histogram empty: " + hist;
    return c;
  }
  const auto target = static_cast<std::uint64_t>(0.99 * static_cast<double>(c.samples - 1)) + 1;
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < bins.size(); ++b) {
    seen += bins[b];
    if (seen >= target) {
      c.p99_us = static_cast<double>(b + 1);  // the bin's upper edge, as LatencyHistogram
      break;
    }
  }
  c.ok = true;
  return c;
}

/// The command line of cyclictest at `period_us`, priority and CPU (-1: any), its histogram in
/// `hist`; `loops` 0: until SIGINT (it then writes the histogram and exits).
inline std::vector<std::string> cyclictest_command(int prio, int period_us, int cpu, long loops,
                                                   const std::string& hist) {
  std::vector<std::string> v{
      "cyclictest", "-m", "-q", "-p", std::to_string(prio), "-i", std::to_string(period_us)};
  if (loops > 0) v.insert(v.end(), {"-l", std::to_string(loops)});
  if (cpu >= 0) v.insert(v.end(), {"-a", std::to_string(cpu)});
  v.insert(v.end(), {"--histogram=10000", "--histfile=" + hist});
  return v;
}

/// cyclictest for `seconds` (blocks), read as read_cyclictest_histogram.
inline Cyclic run_cyclictest(int prio, double seconds, int cpu, const std::string& dir,
                             int period_us = 10000, int late_us = 10000) {
  const std::string hist = dir + "/cyclictest.hist";
  const auto loops = static_cast<long>(seconds * 1e6 / period_us);
  std::string cmd;
  for (const auto& a : cyclictest_command(prio, period_us, cpu, loops, hist)) cmd += a + " ";
  cmd += "> " + dir + "/cyclictest.out 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    Cyclic c;
    c.why = "cyclictest failed: " + cmd;
    return c;
  }
  return read_cyclictest_histogram(hist, late_us);
}

}  // namespace akfilc::test
