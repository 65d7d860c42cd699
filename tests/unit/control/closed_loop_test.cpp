// Closed loop with ideal kinematic robots (control.md sections 10, 11 and 13): single
// integrators, a level UAV, RK4 at dt = 0.01 s on the continuous loop or a 100 Hz sampled
// controller (zero-order hold). Sim 1 and sim 2 of section 13.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "coop/control/controller.hpp"
#include "test_support.hpp"

namespace coop::control {
namespace {

constexpr double kDt = 0.01;

/// A measured figure for RecordProperty (shown in the XML report).
std::string text(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

struct State {
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();
  Vector2dList x;

  State plus(double h, const State& rate) const {
    State out = *this;
    out.p_A += h * rate.p_A;
    for (std::size_t i = 0; i < x.size(); ++i) out.x[i] += h * rate.x[i];
    return out;
  }
};

/// The obstacle and the UGV-local avoidance law of section 13, sim 2.
struct Avoidance {
  bool enabled = false;
  Eigen::Vector2d centre = Eigen::Vector2d(2.26, 0.25);
  double obstacle_radius_m = 0.20;
  double ugv_radius_m = 0.065;
  double rho_0_m = 0.15;
  double k_rep_m3_s = 0.004;
  double v_max_m_s = 0.3;

  double clearance(const Eigen::Vector2d& x) const {
    return (x - centre).norm() - obstacle_radius_m - ugv_radius_m;
  }
  Eigen::Vector2d velocity(const Eigen::Vector2d& x) const {
    const double rho = clearance(x);
    if (!enabled || rho >= rho_0_m) return Eigen::Vector2d::Zero();
    const double push =
        rho <= 0.0 ? v_max_m_s
                   : std::min(k_rep_m3_s * std::pow(1.0 / rho - 1.0 / rho_0_m, 2), v_max_m_s);
    return push * (x - centre).normalized();
  }
};

/// One logged sample at t_k (the controller output at the start of the step).
struct Sample {
  double t = 0.0;
  Eigen::Vector3d e_p = Eigen::Vector3d::Zero();
  double e_s_norm = 0.0;
  double v_A_norm = 0.0;
  double max_v_oa = 0.0;
  double w_G = 0.0;
  double max_abs_s = 0.0;
  double p1_residual = 0.0;
  double min_clearance = 0.0;
  double min_ugv_distance = 0.0;
  double altitude = 0.0;
  bool damping = false;
  Status status = Status::kOk;
};

class Loop {
 public:
  Loop(const ControllerParams& params, const Avoidance& avoidance, bool compensate_oa)
      : controller_(params), avoidance_(avoidance), compensate_oa_(compensate_oa) {
    input_.reserve(16);
  }

  /// Runs `duration_s`; RK4 on the continuous loop, or a sampled controller held for kDt.
  std::vector<Sample> run(State state, double duration_s, bool sampled) {
    std::vector<Sample> log;
    const int steps = static_cast<int>(std::lround(duration_s / kDt));
    for (int k = 0; k <= steps; ++k) {
      const State k1 = rate(state);
      log.push_back(sample(k * kDt, state));
      if (k == steps) break;
      if (sampled) {
        state = state.plus(kDt, k1);
      } else {
        const State k2 = rate(state.plus(0.5 * kDt, k1));
        const State k3 = rate(state.plus(0.5 * kDt, k2));
        const State k4 = rate(state.plus(kDt, k3));
        state.p_A += kDt / 6.0 * (k1.p_A + 2.0 * k2.p_A + 2.0 * k3.p_A + k4.p_A);
        for (std::size_t i = 0; i < state.x.size(); ++i) {
          state.x[i] += kDt / 6.0 * (k1.x[i] + 2.0 * k2.x[i] + 2.0 * k3.x[i] + k4.x[i]);
        }
      }
    }
    return log;
  }

 private:
  /// Applied velocities: p_A' = v_A, x_i' = v_Gi + v_oa,i (the UGV adds its own v_oa).
  State rate(const State& state) {
    const StepOutput& out = step(state);
    EXPECT_EQ(out.status, Status::kOk) << out.message;
    State rate = state;
    rate.p_A = out.v_A_m_s;
    for (std::size_t i = 0; i < state.x.size(); ++i) {
      rate.x[i] = out.ugvs[i].v_m_s + avoidance_.velocity(state.x[i]);
    }
    return rate;
  }

  const StepOutput& step(const State& state) {
    input_.r_world_m.clear();
    input_.v_oa_m_s.clear();
    double max_oa = 0.0;
    for (const Eigen::Vector2d& x : state.x) {
      input_.r_world_m.emplace_back(x.x() - state.p_A.x(), x.y() - state.p_A.y(), -state.p_A.z());
      const Eigen::Vector2d v_oa = avoidance_.velocity(x);
      max_oa = std::max(max_oa, v_oa.norm());
      if (compensate_oa_) input_.v_oa_m_s.push_back(v_oa);
    }
    // Without compensation the controller still gets the broadcast weight, not the v_oa,i.
    input_.w_G_broadcast.reset();
    if (!compensate_oa_) {
      input_.w_G_broadcast = 1.0 + controller_.config().mission().k_oa_s_m * max_oa;
    }
    return controller_.step(input_);
  }

  Sample sample(double t, const State& state) {
    const StepOutput& out = step(state);
    Sample s;
    s.t = t;
    s.status = out.status;
    s.e_p = out.diagnostics.e_p;
    s.e_s_norm = out.diagnostics.e_s_norm_m2;
    s.v_A_norm = out.v_A_m_s.norm();
    s.w_G = out.diagnostics.w_G;
    s.max_abs_s = out.diagnostics.max_abs_s;
    s.p1_residual = out.diagnostics.p1_residual;
    s.damping = out.diagnostics.damping_active;
    s.altitude = state.p_A.z();
    s.min_clearance = 1e9;
    s.min_ugv_distance = 1e9;
    for (std::size_t i = 0; i < state.x.size(); ++i) {
      s.max_v_oa = std::max(s.max_v_oa, avoidance_.velocity(state.x[i]).norm());
      s.min_clearance = std::min(s.min_clearance, avoidance_.clearance(state.x[i]));
      for (std::size_t j = i + 1; j < state.x.size(); ++j) {
        s.min_ugv_distance = std::min(s.min_ugv_distance, (state.x[i] - state.x[j]).norm());
      }
    }
    return s;
  }

  MultiTaskController controller_;
  Avoidance avoidance_;
  bool compensate_oa_;
  StepInput input_;
};

/// Least-squares slope of -ln|e_j(t)| over t in [0, t_end]: the fitted decay rate.
double fitted_rate(const std::vector<Sample>& log, int j, double t_end) {
  double st = 0.0, sy = 0.0, stt = 0.0, sty = 0.0, n = 0.0;
  for (const Sample& s : log) {
    if (s.t > t_end + 1e-9) break;
    const double y = -std::log(std::abs(s.e_p(j)));
    st += s.t;
    sy += y;
    stt += s.t * s.t;
    sty += s.t * y;
    n += 1.0;
  }
  return (n * sty - st * sy) / (n * stt - st * st);
}

double mean_uav_speed(const std::vector<Sample>& log) {
  double sum = 0.0;
  for (const Sample& s : log) sum += s.v_A_norm;
  return sum / static_cast<double>(log.size());
}

double peak(const std::vector<Sample>& log, double Sample::*field) {
  double best = 0.0;
  for (const Sample& s : log) best = std::max(best, s.*field);
  return best;
}

// ---------------------------------------------------------------------------------------------
// Sim 1: primary task only, p_A = (0.2, 0.1, 1.5), four UGVs, sigma* = 0, gamma* = 0.0625.

State sim1_initial_state() {
  State state;
  state.p_A = Eigen::Vector3d(0.2, 0.1, 1.5);
  state.x = {{0.7, 0.4}, {0.9, -0.5}, {-0.2, -0.3}, {0.2, 0.6}};
  return state;
}

ControllerParams sim1_params(Scheme scheme, double k_p) {
  ControllerParams params;
  params.mission.scheme = scheme;
  params.mission.formation_enabled = false;
  params.mission.k_p_1_s = Eigen::Vector3d::Constant(k_p);
  return params;
}

std::vector<Sample> run_sim1(Scheme scheme, double k_p, bool sampled, double duration_s = 10.0) {
  Loop loop(sim1_params(scheme, k_p), Avoidance{}, true);
  return loop.run(sim1_initial_state(), duration_s, sampled);
}

class ControlSim1Decay : public ::testing::TestWithParam<std::tuple<Scheme, double>> {};

TEST_P(ControlSim1Decay, PrimaryErrorDecaysAsExpOfMinusKpT) {
  const auto [scheme, k_p] = GetParam();
  const std::vector<Sample> log = run_sim1(scheme, k_p, false, 5.0);
  for (int j = 0; j < 3; ++j) {
    const double rate = fitted_rate(log, j, 5.0);
    RecordProperty("fitted_rate_" + std::to_string(j), text(rate));
    EXPECT_NEAR(rate, k_p, 0.01 * k_p) << "component " << j;
    for (const Sample& s : log) {
      const double expected = log.front().e_p(j) * std::exp(-k_p * s.t);
      ASSERT_NEAR(s.e_p(j), expected, 0.01 * std::abs(expected)) << "t = " << s.t;
    }
  }
}

TEST_P(ControlSim1Decay, SampledControllerDecaysAtTheDiscreteRate) {
  const auto [scheme, k_p] = GetParam();
  const std::vector<Sample> log = run_sim1(scheme, k_p, true, 5.0);
  const double discrete_rate = -std::log(1.0 - k_p * kDt) / kDt;
  for (int j = 0; j < 3; ++j) {
    const double rate = fitted_rate(log, j, 5.0);
    RecordProperty("fitted_rate_" + std::to_string(j), text(rate));
    // control.md asks for 1 %; the O(T^2) terms of 11 leave <= 0.14 % here, so hold 0.25 %.
    EXPECT_NEAR(rate, discrete_rate, 0.0025 * discrete_rate) << "component " << j;
  }
}

INSTANTIATE_TEST_SUITE_P(SchemesAndGains, ControlSim1Decay,
                         ::testing::Combine(::testing::Values(Scheme::kScheme1, Scheme::kScheme2),
                                            ::testing::Values(0.5, 1.0, 2.0)),
                         [](const ::testing::TestParamInfo<std::tuple<Scheme, double>>& info) {
                           const double k_p = std::get<1>(info.param);
                           return std::string(to_string(std::get<0>(info.param))) + "_kp" +
                                  (k_p == 0.5   ? "0_5"
                                   : k_p == 1.0 ? "1"
                                                : "2");
                         });

class ControlSim1 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scheme1_ = new std::vector<Sample>(run_sim1(Scheme::kScheme1, 1.0, false));
    scheme2_ = new std::vector<Sample>(run_sim1(Scheme::kScheme2, 1.0, false));
  }
  static void TearDownTestSuite() {
    delete scheme1_;
    delete scheme2_;
  }
  static std::vector<Sample>* scheme1_;
  static std::vector<Sample>* scheme2_;
};
std::vector<Sample>* ControlSim1::scheme1_ = nullptr;
std::vector<Sample>* ControlSim1::scheme2_ = nullptr;

TEST_F(ControlSim1, BothSchemesHaveTheSameErrorTrajectory) {
  double max_difference = 0.0;
  for (std::size_t k = 0; k < scheme1_->size(); ++k) {
    max_difference =
        std::max(max_difference, ((*scheme1_)[k].e_p - (*scheme2_)[k].e_p).cwiseAbs().maxCoeff());
  }
  RecordProperty("max_e_p_difference", text(max_difference));
  EXPECT_LT(max_difference, 1e-10);
}

TEST_F(ControlSim1, MeanUavSpeedIs3_38TimesHigherInScheme1) {
  const double s1 = mean_uav_speed(*scheme1_);
  const double s2 = mean_uav_speed(*scheme2_);
  RecordProperty("mean_v_A_scheme1", text(s1));
  RecordProperty("mean_v_A_scheme2", text(s2));
  EXPECT_NEAR(s1, 0.1045, 0.001);
  EXPECT_NEAR(s2, 0.0309, 0.0003);
  EXPECT_GT(s1, s2);
  EXPECT_NEAR(s1 / s2, 3.38, 0.03);
}

TEST_F(ControlSim1, PeakUavSpeedAndFinalAltitudeMatchSection13) {
  EXPECT_NEAR(peak(*scheme1_, &Sample::v_A_norm), 0.504, 0.005);
  EXPECT_NEAR(peak(*scheme2_, &Sample::v_A_norm), 0.255, 0.003);
  EXPECT_NEAR(scheme1_->back().altitude, 2.52, 0.01);
  EXPECT_NEAR(scheme2_->back().altitude, 1.76, 0.01);
}

TEST_F(ControlSim1, UgvsStayInTheFieldOfView) {
  EXPECT_LE(peak(*scheme1_, &Sample::max_abs_s), 0.47);
  EXPECT_LE(peak(*scheme2_, &Sample::max_abs_s), 0.47);
}

TEST_F(ControlSim1, P1HoldsEveryCycle) {
  EXPECT_LT(peak(*scheme1_, &Sample::p1_residual), 1e-13);
  EXPECT_LT(peak(*scheme2_, &Sample::p1_residual), 1e-13);
}

// ---------------------------------------------------------------------------------------------
// Sim 2: primary + formation + drift + obstacle avoidance, Scheme 2 with adaptive W.

State sim2_initial_state() {
  State state;
  state.p_A = Eigen::Vector3d(0.3, -0.2, 1.5);
  state.x = {{0.6, 0.1}, {0.05, 0.55}, {-0.5, -0.1}, {0.1, -0.7}};
  return state;
}

ControllerParams sim2_params() {
  ControllerParams params;
  params.mission.scheme = Scheme::kScheme2Adaptive;
  params.mission.formation_enabled = true;
  params.mission.formation_radius_m = 0.5;
  params.mission.k_s_1_s = 1.0;
  params.mission.v_nav_m_s = Eigen::Vector2d(0.1, 0.0);
  params.mission.k_oa_s_m = 200.0;
  return params;
}

struct Window {
  double start = -1.0;
  double end = -1.0;
  int count = 0;
};

Window oa_window(const std::vector<Sample>& log) {
  Window w;
  bool active = false;
  for (const Sample& s : log) {
    const bool now = s.max_v_oa > 0.0;
    if (now && !active) {
      ++w.count;
      w.start = s.t;
    }
    if (now) w.end = s.t;
    active = now;
  }
  return w;
}

double max_in_window(const std::vector<Sample>& log, const Window& w,
                     const std::function<double(const Sample&)>& value) {
  double best = 0.0;
  for (const Sample& s : log) {
    if (s.t >= w.start && s.t <= w.end) best = std::max(best, value(s));
  }
  return best;
}

class ControlSim2 : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Avoidance avoidance;
    avoidance.enabled = true;
    Loop compensated(sim2_params(), avoidance, true);
    with_ = new std::vector<Sample>(compensated.run(sim2_initial_state(), 40.0, false));
    Loop uncompensated(sim2_params(), avoidance, false);
    without_ = new std::vector<Sample>(uncompensated.run(sim2_initial_state(), 40.0, false));
  }
  static void TearDownTestSuite() {
    delete with_;
    delete without_;
  }
  static const Sample& at(double t) { return (*with_)[static_cast<std::size_t>(t / kDt + 0.5)]; }
  static std::vector<Sample>* with_;
  static std::vector<Sample>* without_;
};
std::vector<Sample>* ControlSim2::with_ = nullptr;
std::vector<Sample>* ControlSim2::without_ = nullptr;

TEST_F(ControlSim2, PrimaryAndFormationErrorsConverge) {
  EXPECT_NEAR(at(0.0).e_p.norm(), 0.214, 0.001);
  EXPECT_NEAR(at(5.0).e_p.norm(), 1.4e-3, 0.1e-3);
  EXPECT_NEAR(at(0.0).e_s_norm, 0.232, 0.001);
  EXPECT_NEAR(at(5.0).e_s_norm, 1.4e-2, 0.1e-2);
  EXPECT_LT(at(12.0).e_s_norm, 1e-4);
}

TEST_F(ControlSim2, AvoidanceIsActiveInOneWindowFrom13_1To30_3s) {
  const Window w = oa_window(*with_);
  RecordProperty("oa_start_s", text(w.start));
  RecordProperty("oa_end_s", text(w.end));
  EXPECT_EQ(w.count, 1);
  EXPECT_NEAR(w.start, 13.14, 0.05);
  EXPECT_NEAR(w.end, 30.27, 0.05);
}

TEST_F(ControlSim2, CompensationKeepsThePrimaryErrorTinyDuringAvoidance) {
  const Window w = oa_window(*with_);
  const double max_e_p = max_in_window(*with_, w, [](const Sample& s) { return s.e_p.norm(); });
  RecordProperty("max_e_p_during_oa", text(max_e_p));
  EXPECT_LT(max_e_p, 1e-6);
  EXPECT_LE(max_e_p, at(w.start).e_p.norm() * (1.0 + 1e-6));
}

TEST_F(ControlSim2, WithoutCompensationThePrimaryErrorReaches2e2) {
  const Window w = oa_window(*without_);
  const double max_e_p = max_in_window(*without_, w, [](const Sample& s) { return s.e_p.norm(); });
  RecordProperty("max_e_p_during_oa_uncompensated", text(max_e_p));
  EXPECT_NEAR(max_e_p, 2.2e-2, 0.3e-2);
}

TEST_F(ControlSim2, FormationIsPerturbedDuringAvoidanceAndRecovers) {
  const Window w = oa_window(*with_);
  const double peak_e_s = max_in_window(*with_, w, [](const Sample& s) { return s.e_s_norm; });
  RecordProperty("peak_e_s_during_oa", text(peak_e_s));
  EXPECT_NEAR(peak_e_s, 0.138, 0.003);
  double last_above = w.end;
  for (const Sample& s : *with_) {
    if (s.t > w.end && s.e_s_norm >= 0.01 * peak_e_s) last_above = s.t;
  }
  RecordProperty("e_s_recovery_s", text(last_above - w.end));
  EXPECT_NEAR(last_above - w.end, 1.87, 0.05);
}

TEST_F(ControlSim2, AdaptiveWeightAndClearancesMatchSection13) {
  EXPECT_NEAR(peak(*with_, &Sample::max_v_oa), 0.155, 0.003);
  EXPECT_NEAR(peak(*with_, &Sample::w_G), 31.9, 0.5);
  double min_clearance = 1e9;
  double min_distance = 1e9;
  for (const Sample& s : *with_) {
    min_clearance = std::min(min_clearance, s.min_clearance);
    min_distance = std::min(min_distance, s.min_ugv_distance);
  }
  EXPECT_NEAR(min_clearance, 0.078, 0.002);
  EXPECT_NEAR(min_distance, 0.56, 0.01);
}

TEST_F(ControlSim2, DampingNeverTurnsOn) {
  for (const Sample& s : *with_) ASSERT_FALSE(s.damping) << "t = " << s.t;
}

}  // namespace
}  // namespace coop::control
