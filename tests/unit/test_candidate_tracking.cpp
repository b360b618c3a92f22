// auto's score by the tracking each candidate's plan gives (learning/candidate_tracking.hpp):
// the chosen plan scores the measured error, every other one the error its own plan would have
// left on the trial's estimate, and nothing is scored where the plant did not get the plan.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/learning/candidate_tracking.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

namespace {

constexpr int kN = 200;

ArxModel paper_x(double b = 0.000691) {
  return ArxModel::from_transfer_function(TransferFunction::first_order(b, 0.9324), 0.0, 1, 1);
}

/// An auto predictor that has seen the gain wear 1 % per trial: its trends differ from hold.
Predictor worn_predictor() {
  Predictor p(PredictorKind::automatic, paper_x());
  for (int i = 0; i < 4; ++i) {
    TrialEstimate e{paper_x(0.000691 * (1.0 - 0.01 * i)), Eigen::MatrixXd::Identity(3, 3) * 1e-14};
    p.observe(e);
  }
  return p;
}

struct Planned {
  Predictor predictor = worn_predictor();
  IlcLaw law{Weights{}, SolverKind::riccati};
  IlcLaw scratch{Weights{}, SolverKind::riccati};
  Eigen::VectorXd u_i = Eigen::VectorXd::Constant(kN, 50.0);
  Eigen::VectorXd e_i = Eigen::VectorXd::LinSpaced(kN, 1e-3, -1e-3);
  Eigen::VectorXd chosen;
  CandidateTracking tracking;

  Planned() {
    chosen = law.update(predictor.current(), predictor.forecast(), 0.0, u_i, e_i);
    tracking.plan(scratch, predictor.current(), predictor, 0.0, u_i, e_i, chosen);
  }
};

double mean_square(const Eigen::VectorXd& v) {
  return v.squaredNorm() / static_cast<double>(v.size());
}

}  // namespace

TEST(CandidateTracking, TheChosenPlanScoresTheMeasuredErrorAndTheOthersTheirCounterfactual) {
  Planned p;
  const ArxModel next = paper_x(0.000691 * 0.96);  // what the next trial's filter found
  const Eigen::VectorXd e_next = Eigen::VectorXd::LinSpaced(kN, 2e-4, 1e-4);
  const auto scores = p.tracking.score(next, p.chosen, e_next, nullptr);
  ASSERT_TRUE(scores.has_value());
  EXPECT_DOUBLE_EQ((*scores)[p.predictor.choice()], mean_square(e_next));
  int differ = 0;
  for (int c = 0; c < CandidateTracking::kCandidates; ++c) {
    IlcLaw law{Weights{}, SolverKind::riccati};
    const Eigen::VectorXd u_c =
        law.update(p.predictor.current(), p.predictor.candidate_forecast(c), 0.0, p.u_i, p.e_i);
    const Eigen::VectorXd e_c = e_next - (simulate(next, 0.0, u_c) - simulate(next, 0.0, p.chosen));
    EXPECT_NEAR((*scores)[c], mean_square(e_c), 1e-12 * mean_square(e_c)) << "candidate " << c;
    differ += (u_c - p.chosen).norm() > 1e-6 * p.chosen.norm() ? 1 : 0;
  }
  EXPECT_GE(differ, 2) << "the trends must plan otherwise than hold here";
}

TEST(CandidateTracking, NothingIsScoredWhereThePlantDidNotReceiveThePlan) {
  Planned p;
  const Eigen::VectorXd e = Eigen::VectorXd::Constant(kN, 1e-4);
  Eigen::VectorXd corrected = p.chosen;
  corrected(50) += 1e-3 * p.chosen.cwiseAbs().maxCoeff();  // a within-trial correction, a clamp
  EXPECT_FALSE(p.tracking.score(paper_x(), corrected, e, nullptr).has_value());
  const std::vector<std::uint8_t> none(kN + 1, 0);
  EXPECT_FALSE(p.tracking.score(paper_x(), p.chosen, e, none.data()).has_value());
  CandidateTracking unplanned;
  EXPECT_FALSE(unplanned.score(paper_x(), p.chosen, e, nullptr).has_value());
}

TEST(CandidateTracking, OnlyValidSamplesCount) {
  Planned p;
  Eigen::VectorXd e = Eigen::VectorXd::Constant(kN, 1e-4);
  e(99) = 1.0;  // y(100) lost: its bridged error must not count
  std::vector<std::uint8_t> valid(kN + 1, 1);
  valid[100] = 0;
  const auto scores = p.tracking.score(paper_x(), p.chosen, e, valid.data());
  ASSERT_TRUE(scores.has_value());
  EXPECT_NEAR((*scores)[p.predictor.choice()], 1e-8, 1e-20);
}

TEST(CandidateTracking, StateRoundTripsAndRefusesOtherSizes) {
  Planned p;
  const Eigen::VectorXd e = Eigen::VectorXd::Constant(kN, 1e-4);
  CandidateTracking restored;
  restored.import_state(p.tracking.export_state(), kN);
  EXPECT_EQ(restored.score(paper_x(), p.chosen, e, nullptr),
            p.tracking.score(paper_x(), p.chosen, e, nullptr));
  std::vector<double> short_state = p.tracking.export_state();
  short_state.pop_back();
  EXPECT_THROW(restored.import_state(short_state, kN), std::invalid_argument);
  restored.import_state({}, kN);  // a state written before the plans were kept
  EXPECT_FALSE(restored.planned());
}
