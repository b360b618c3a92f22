#pragma once
// The settings blocks that scenario files and the daemon's configuration share (`filter`,
// `state_filter`, `predictor` / `predictor_settings`, `divergence`), so that a block can be
// copied between the two unchanged. Each block is a table of its keys: the table drives the
// reading (range-checked, unknown keys rejected) and the daemon's learning hash alike, so a key
// added to the reader counts for the learned state without a second list to update.

#include <span>
#include <variant>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/estimation/parameter_filter.hpp>
#include <akfilc/estimation/predictor.hpp>
#include <akfilc/estimation/state_filter.hpp>
#include <akfilc/learning/diagnostics.hpp>
#include <akfilc/learning/solver.hpp>
#include <akfilc/learning/within_trial.hpp>

namespace akfilc {

/// One key of a settings block of type T and the member it is stored in.
template <class T>
struct BlockField {
  const char* key;
  std::variant<double T::*, int T::*, bool T::*> member;
  Range range{};  ///< a number's
  long lo = 0;    ///< an integer's bounds
  long hi = 0;
  /// A consistency check once this key is read (nullptr: none): true if the block is valid;
  /// `check_what` is then the message against this key.
  bool (*check)(const T&) = nullptr;
  const char* check_what = nullptr;
};

std::span<const BlockField<ParameterFilterConfig>> block_fields(const ParameterFilterConfig*);
std::span<const BlockField<StateFilterConfig>> block_fields(const StateFilterConfig*);
std::span<const BlockField<PredictorConfig>> block_fields(const PredictorConfig*);
std::span<const BlockField<DivergenceConfig>> block_fields(const DivergenceConfig*);
/// The numbers of `within_trial` (its `mode` is read by read_within_trial, hashed by the caller).
std::span<const BlockField<WithinTrialConfig>> block_fields(const WithinTrialConfig*);

/// Reads every key of the block into `out` (its values are the defaults), then rejects unknown
/// ones.
template <class T>
void read_block(YamlMap& block, T& out) {
  for (const BlockField<T>& f : block_fields(static_cast<const T*>(nullptr))) {
    if (const auto* d = std::get_if<double T::*>(&f.member)) {
      out.*(*d) = block.number(f.key, out.*(*d), f.range);
    } else if (const auto* i = std::get_if<int T::*>(&f.member)) {
      out.*(*i) = static_cast<int>(block.integer(f.key, out.*(*i), f.lo, f.hi));
    } else {
      const auto b = std::get<bool T::*>(f.member);
      out.*b = block.boolean(f.key, out.*b);
    }
    if (f.check && !f.check(out)) block.fail(f.key, f.check_what);
  }
  block.finish();
}

inline void read_filter(YamlMap& block, ParameterFilterConfig& out) {
  read_block(block, out);
}
inline void read_state_filter(YamlMap& block, StateFilterConfig& out) {
  read_block(block, out);
}
inline void read_predictor_settings(YamlMap& block, PredictorConfig& out) {
  read_block(block, out);
}
inline void read_divergence(YamlMap& block, DivergenceConfig& out) {
  read_block(block, out);
}
/// The weights of a `learning` section: q, and rho or bandwidth_hz (not both).
/// period > 0: bandwidth_hz is checked against its Nyquist frequency here (0: by check_bandwidth
/// once the period is known).
void read_weights(YamlMap& learning, Weights& out, double period);
/// Fails on `bandwidth_hz` of `learning` if it is not below the Nyquist frequency 1 / (2 Ts).
void check_bandwidth(const YamlMap& learning, const Weights& w, double period);
/// Fails on `bandwidth_hz` if the rho it gives an axis (learning_bandwidth.hpp) is not in
/// (0, 1e15], as where the nominal model has no gain at that frequency.
void check_bandwidth_rho(const YamlMap& learning, const Weights& w, double period,
                         const ArxModel& nominal, const std::string& axis);
/// `within_trial`: mode (off, inverse) and the table's numbers.
void read_within_trial(YamlMap& block, WithinTrialConfig& out);

}  // namespace akfilc
