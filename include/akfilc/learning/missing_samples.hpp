#pragma once
// The tracking error of a trial with missing or rejected samples, made fit for the ILC update.
//
// The update (spec eq. 14, u_{i+1} = u_i + L e_i) acts on the whole lifted error vector. Setting
// e(k) = 0 where y(k) was lost punches a notch of depth e(k) into an otherwise smooth error, and
// L, which inverts a low-pass plant, answers a notch with a large high-frequency input that the
// next trial's axis cannot follow (docs/daemon.md, bad samples).
//
// What is used instead: the error at an invalid sample is the straight line between the nearest
// valid samples on both sides (the nearest one where there is only one side). That is what a
// smooth error would have been there to first order, it adds no spectral content the plant
// could not have produced, and a sample that was never measured still contributes nothing new.

#include <cstdint>

#include <Eigen/Core>

namespace akfilc {

/// Replaces e(k) where valid[k] == 0 by linear interpolation between the nearest valid samples
/// (held flat before the first and after the last valid one; all zero if none is valid).
/// `valid` has e.size() entries. Returns the number of samples replaced.
int bridge_invalid_samples(Eigen::Ref<Eigen::VectorXd> e, const std::uint8_t* valid);

}  // namespace akfilc
