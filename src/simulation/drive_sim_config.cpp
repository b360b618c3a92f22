#include <algorithm>
#include <cmath>

#include <akfilc/simulation/drive_sim_config.hpp>

namespace akfilc::drive {

GainLifetime gain_lifetime(const DriveSimConfig& config) {
  GainLifetime out;
  for (const auto& d : config.axes) {
    const double wear = d.plant.variation.wear;
    if (!(wear > 0.0)) continue;
    // The first i with 1 - wear i <= 0 (the check of akf-ilc-sim), rounding aside.
    auto i = static_cast<int>(std::min(std::ceil(1.0 / wear), 1e9));
    while (i > 0 && 1.0 - wear * (i - 1) <= 0.0) --i;
    while (1.0 - wear * i > 0.0) ++i;
    if (out.trial < 0 || i < out.trial) out = {i, d.name};
  }
  return out;
}

}  // namespace akfilc::drive
