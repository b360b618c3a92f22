#pragma once
// The learning law's input-change weight from a learning bandwidth (docs/algorithm.md 6, "The
// weights"):
//
//     rho = q |G0(e^{j 2 pi f_b Ts})|^2   on the axis's nominal model G0.
//
// On a repetitive plant the law removes the share q|G|^2 / (q|G|^2 + rho) of the error at each
// frequency per trial (Q = q I, R = rho I, the lifted G nearly circulant), so f_b is where it
// removes half, whatever the axis's gain or order (more below and less above where |G0| falls
// with frequency; a resonance above f_b learns faster than f_b itself). A fixed rho instead
// learns an axis of ten times the gain up to a higher frequency, and a second-order axis, whose
// gain falls faster, up to a lower one.

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

/// rho for half the error removed per trial at f_b [Hz] on model m (q > 0, 0 < f_b < 1/(2 Ts)).
double bandwidth_rho(const ArxModel& m, double q, double bandwidth_hz, double period);
/// The learning bandwidth of a given rho on model m: the lowest frequency [Hz] where
/// q |G(f)|^2 <= rho (on a grid of 1000 points up to Nyquist); the Nyquist frequency if none.
double equivalent_bandwidth(const ArxModel& m, double q, double rho, double period);

}  // namespace akfilc
