#include <akfilc/learning/missing_samples.hpp>

namespace akfilc {

int bridge_invalid_samples(Eigen::Ref<Eigen::VectorXd> e, const std::uint8_t* valid) {
  const auto n = static_cast<int>(e.size());
  int replaced = 0;
  int last = -1;  // the last valid index seen
  for (int k = 0; k <= n; ++k) {
    if (k < n && valid[k] == 0) continue;
    // Samples last+1 .. k-1 are invalid: bridge them from e(last) to e(k).
    const int gap = k - last - 1;
    if (gap > 0) {
      replaced += gap;
      for (int m = last + 1; m < k; ++m) {
        if (last < 0 && k >= n) {
          e(m) = 0.0;  // nothing valid at all
        } else if (last < 0) {
          e(m) = e(k);  // before the first valid sample: held
        } else if (k >= n) {
          e(m) = e(last);  // after the last valid sample: held
        } else {
          const double t = static_cast<double>(m - last) / static_cast<double>(k - last);
          e(m) = (1.0 - t) * e(last) + t * e(k);
        }
      }
    }
    last = k;
  }
  return replaced;
}

}  // namespace akfilc
