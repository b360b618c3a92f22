#include <array>

#include <akfilc/config/settings_blocks.hpp>
#include <akfilc/learning/learning_bandwidth.hpp>

namespace akfilc {

namespace {

const Range kPositive = Range::positive();
const Range kNonNegative = Range::non_negative();
const Range kUnit = Range::open(0, 1);
// Factors on error norms: (1, inf).
const Range kRatio{1.0, 1e308, true, false};

using F = ParameterFilterConfig;
const std::array<BlockField<F>, 12> kFilter = {{
    {"alpha", &F::alpha, kUnit},
    {"beta", &F::beta, kUnit},
    {"u_gate", &F::u_gate, kNonNegative},
    {"reps0", &F::reps0, kPositive},
    {"reps_min", &F::reps_min, kPositive},
    {"qth_std_init", &F::qth_std_init, kPositive},
    {"qth_std_min", &F::qth_std_min, kPositive},
    {"qth_std_max", &F::qth_std_max, kPositive, 0, 0,
     [](const F& c) { return !(c.qth_std_max < c.qth_std_min); }, "must be >= qth_std_min"},
    {"p0_std", &F::p0_std, kPositive},
    {"p0_offset_std", &F::p0_offset_std, kPositive},
    {"trial_std", &F::trial_std, kNonNegative},
    {"trial_offset_std", &F::trial_offset_std, kNonNegative},
}};

using S = StateFilterConfig;
const std::array<BlockField<S>, 7> kStateFilter = {{
    {"alpha", &S::alpha, kUnit},
    {"beta", &S::beta, kUnit},
    {"qx0", &S::qx0, kPositive},
    {"rx0", &S::rx0, kPositive},
    {"qx_min", &S::qx_min, kPositive},
    {"rx_min", &S::rx_min, kPositive},
    {"p0", &S::p0, kPositive},
}};

using P = PredictorConfig;
const std::array<BlockField<P>, 10> kPredictor = {{
    {"acc_std", &P::acc_std, kNonNegative},
    {"acc_offset_std", &P::acc_offset_std, kNonNegative},
    {"rate0_std", &P::rate0_std, kPositive},
    {"rate0_offset_std", &P::rate0_offset_std, kPositive},
    {"forgetting", &P::forgetting, kUnit},
    {"switch_on", &P::switch_on, kUnit},
    {"switch_off", &P::switch_off, kPositive, 0, 0,
     [](const P& c) { return !(c.switch_off < c.switch_on); }, "must be >= switch_on"},
    {"min_evidence", &P::min_evidence, {}, 1, 1000},
    {"guard_radius", &P::guard_radius, kUnit},
    {"guard_separation", &P::guard_separation, kPositive},
}};

using D = DivergenceConfig;
const std::array<BlockField<D>, 4> kDivergence = {{
    {"enabled", &D::enabled},
    {"worse_than_idle", &D::worse_than_idle, kRatio},
    {"streak", &D::streak, kRatio},
    {"significance", &D::significance, kRatio},
}};

using W = WithinTrialConfig;
// `mode` is a word, read beside the table (read_within_trial).
const std::array<BlockField<W>, 11> kWithinTrial = {{
    {"gain", &W::gain, Range{0.0, 1.0, true, false}},
    {"clip", &W::clip, kPositive},
    {"filter_cutoff", &W::filter_cutoff, kNonNegative},
    {"map_limit", &W::map_limit, kPositive},
    {"residual_limit", &W::residual_limit, kPositive},
    {"cut_error", &W::cut_error, kRatio},
    {"error_growth", &W::error_growth, kRatio},
    {"recovery", &W::recovery, Range{1.0, 1e308, false, false}},
    {"min_gain", &W::min_gain, Range::open(0, 1)},
    {"structure_limit", &W::structure_limit, Range{0.0, 2.0, true, false}},
    {"start_sample", &W::start_sample, {}, 0, 10000000},
}};

// A member added to one of the structs needs a row in its table (or a decision to leave it out
// of both the files and the hash): these make the compiler ask.
static_assert(sizeof(F) == kFilter.size() * sizeof(double),
              "ParameterFilterConfig: update kFilter");
static_assert(sizeof(S) == kStateFilter.size() * sizeof(double),
              "StateFilterConfig: update kStateFilter");
static_assert(sizeof(P) == kPredictor.size() * sizeof(double),  // 9 doubles, an int, padding
              "PredictorConfig: update kPredictor");
static_assert(sizeof(D) == kDivergence.size() * sizeof(double),  // a bool, padding, 3 doubles
              "DivergenceConfig: update kDivergence");

static_assert(sizeof(W) == kWithinTrial.size() * sizeof(double),  // 10 doubles, an int, a mode
              "WithinTrialConfig: update kWithinTrial");

}  // namespace

void read_weights(YamlMap& learning, Weights& out, double period) {
  out.q = learning.number("q", out.q, Range{0, 1e15, true, false});
  out.rho = learning.number("rho", out.rho, Range{0, 1e15, true, false});
  if (learning.has("bandwidth_hz")) {
    if (learning.has("rho")) learning.fail("bandwidth_hz", "give rho or bandwidth_hz, not both");
    out.bandwidth_hz = learning.number("bandwidth_hz", out.bandwidth_hz, Range::positive());
    if (period > 0.0) check_bandwidth(learning, out, period);
  }
}

void check_bandwidth(const YamlMap& learning, const Weights& w, double period) {
  if (w.bandwidth_hz > 0.0 && !(w.bandwidth_hz < 0.5 / period)) {
    learning.fail("bandwidth_hz", "must be below the Nyquist frequency 1 / (2 period) = " +
                                      std::to_string(0.5 / period) + " Hz");
  }
}

void check_bandwidth_rho(const YamlMap& learning, const Weights& w, double period,
                         const ArxModel& nominal, const std::string& axis) {
  if (!(w.bandwidth_hz > 0.0)) return;
  const double rho = bandwidth_rho(nominal, w.q, w.bandwidth_hz, period);
  if (!(rho > 0.0 && rho <= 1e15)) {
    learning.fail("bandwidth_hz",
                  "gives axis " + axis + " rho = " + std::to_string(rho) +
                      ", outside (0, 1e15]: its nominal model has no usable gain at " +
                      std::to_string(w.bandwidth_hz) + " Hz");
  }
}

void read_within_trial(YamlMap& block, WithinTrialConfig& out) {
  out.mode = parse_within_trial_mode(block.choice("mode", to_string(out.mode), {"off", "inverse"}));
  read_block(block, out);
}

std::span<const BlockField<W>> block_fields(const W*) {
  return kWithinTrial;
}

std::span<const BlockField<F>> block_fields(const F*) {
  return kFilter;
}
std::span<const BlockField<S>> block_fields(const S*) {
  return kStateFilter;
}
std::span<const BlockField<P>> block_fields(const P*) {
  return kPredictor;
}
std::span<const BlockField<D>> block_fields(const D*) {
  return kDivergence;
}

}  // namespace akfilc
