#pragma once
// What a model must satisfy before the learning law may plan with it (docs/algorithm.md, "The
// model guard"; spec 5a "never plan with an unstable model", spec 10):
//   - stable: every pole strictly inside |z| < max_radius;
//   - no near pole-zero cancellation: no zero of B(z) within min_separation of a pole (a
//     near-cancelling pair is a direction the filter cannot identify; planning with it puts a
//     sharp, spurious feature into the model inverse);
//   - a static gain B(1)/A(1) that is finite and not zero (its sign is not compared with the
//     nominal model's: a nominal model of the wrong sign is what the filter corrects).
// Checks are O(na^3 + nb^3), for the learning thread between trials.

#include <string>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

struct ModelGuardConfig {
  double max_radius = 0.9999;    ///< largest pole magnitude allowed
  double min_separation = 0.02;  ///< smallest |pole - zero| allowed
};

/// Empty when m may be planned with; otherwise why not, e.g. "pole 1.002 outside |z| < 0.9999".
std::string model_problem(const ArxModel& m, const ArxModel& nominal,
                          const ModelGuardConfig& config = {});

/// The largest pole magnitude of A(z) (0 for na = 0).
double spectral_radius(const ArxModel& m);

}  // namespace akfilc
