#pragma once
// The Controller's parts (controller.hpp): the configuration they share, the two threads' sides
// and the hand-off between them.

#include <stdexcept>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "shared_state.hpp"
#include "trial_handoff.hpp"
#include "trial_learner.hpp"
#include "trial_loop.hpp"
#include <akfilc/daemon/controller.hpp>

namespace akfilc::daemon {

namespace detail {

inline std::vector<Eigen::VectorXd> reference_columns(const DaemonConfig& c) {
  const int N = c.trial.samples;
  if (c.trial.reference.samples() != N ||
      c.trial.reference.axes() != static_cast<int>(c.axes.size())) {
    throw std::invalid_argument("controller: the reference does not match N or the axes");
  }
  std::vector<Eigen::VectorXd> r;
  for (std::size_t j = 0; j < c.axes.size(); ++j)
    r.emplace_back(c.trial.reference.table().col(static_cast<Eigen::Index>(j)));
  return r;
}

}  // namespace detail

struct Controller::Impl {
  Impl(const DaemonConfig& config, can::Bus& bus_, LoopHooks hooks)
      : cfg(config),
        bus(bus_),
        hash(learning_hash(config)),
        reference(detail::reference_columns(cfg)),
        handoff(cfg.axes.size(), cfg.trial.samples),
        learner(cfg, reference, handoff, shared, hash),
        loop(cfg, bus, reference, handoff, shared, hooks) {}

  DaemonConfig cfg;
  can::Bus& bus;
  std::uint64_t hash;
  std::vector<Eigen::VectorXd> reference;  // r(0..N) per axis
  TrialHandoff handoff;
  SharedState shared;
  TrialLearner learner;
  TrialLoop loop;
  std::int64_t first_trial = 0;
  std::thread loop_thread;
  std::thread learner_thread;
};

}  // namespace akfilc::daemon
