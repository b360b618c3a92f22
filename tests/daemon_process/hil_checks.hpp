#pragma once
// Checks of the HIL tests whose verdict must not depend on how loaded the host of the VM is: the
// learning judged against the offline run at the same number of learned trials (and candump's log
// with the frames its own socket dropped, ../support/candump_log.hpp).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "../support/candump_log.hpp"
#include "process_harness.hpp"
#include <akfilc/experiment/runner.hpp>

namespace akfilc::test {

/// The daemon's trial i has learned from as many trials as were learned before it; a trial not
/// learned from changes nothing learned. Its error is that of the offline run's trial with that
/// many updates, whatever number of trials a stall of the VM cost.
inline std::vector<std::size_t> offline_counterparts(const std::vector<TrialLine>& lines) {
  std::vector<std::size_t> out;
  std::size_t learned = 0;
  for (const auto& l : lines) {
    out.push_back(learned);
    if (l.learned) ++learned;
  }
  return out;
}

struct MaeComparison {
  double daemon = 0.0;   ///< mean MAE of the last trials (finite ones)
  double offline = 0.0;  ///< mean MAE of their offline counterparts
  int trials = 0;
};

/// The last `last` trials of `axis` against their offline counterparts.
inline MaeComparison compare_with_offline(const std::vector<TrialLine>& lines,
                                          const MethodRun& offline, std::size_t axis,
                                          std::size_t last) {
  const auto twin = offline_counterparts(lines);
  MaeComparison c;
  for (std::size_t i = lines.size() > last ? lines.size() - last : 0; i < lines.size(); ++i) {
    const double m = lines[i].mae[axis];
    if (!std::isfinite(m) || twin[i] >= offline.trials.size()) continue;
    c.daemon += m;
    c.offline += offline.trials[twin[i]][axis].mae;
    ++c.trials;
  }
  if (c.trials > 0) {
    c.daemon /= c.trials;
    c.offline /= c.trials;
  }
  return c;
}

}  // namespace akfilc::test
