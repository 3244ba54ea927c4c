// The per-tick path (estimation + model + WECC with the active-set solver) allocates nothing:
// this binary replaces the global operator new and counts calls while a tick runs.

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "control/state_estimator.hpp"
#include "control/wecc.hpp"
#include "counting_new.hpp"
#include "plant.hpp"
#include "wecc_test_support.hpp"

namespace exodyad::control {
namespace {

TEST(NoAllocation, CountingWorks) {
  g_counting = true;
  auto* p = new int(3);
  g_counting = false;
  delete p;
  EXPECT_EQ(g_allocations.exchange(0), 1);
}

TEST(NoAllocation, EstimationAndWeccTicksAllocateNothing) {
  model::ModelParameters params;
  params.rotor_inertia = testing::kRotorInertia;
  const auto model = model::ExoModel::load(testing::x2_urdf(), params);
  StateEstimator estimator(*model, EstimatorConfig{});
  WeccConfig config;
  config.rotor_inertia = model->rotor_inertia();
  Wecc wecc(config);
  testing::Plant plant(*model, 7);
  testing::UserGains user;
  plant.q = Vec5(0.05, 0.5, 0.8, -0.2, 0.1);
  ExoState state;
  WeccOutput out;
  Vec4 command = Vec4::Zero();
  long ticks = 0;
  for (int k = 0; k < 2000; ++k) {
    // Every phase: stance, double stance, flying (the hanging model), and conflicting limits.
    const int phase = (k / 250) % 4;
    plant.hanging = phase == 3;
    plant.alpha = phase == 0 ? 1.0 : (phase == 1 ? 0.5 : 0.0);
    plant.foot_force[0] = phase <= 1 ? 400.0 : 0.0;
    plant.foot_force[1] = phase == 1 || phase == 2 ? 400.0 : 0.0;
    const Vec5 q_ref(0.05, 0.5 + 0.6 * std::sin(k * 0.01), 0.8, -0.2, 0.1 + 0.1 * (k % 7));
    plant.advance(command, q_ref, Vec5::Zero(), user, Vec5::Zero(), 0.003);
    const ExoMeasurement m = plant.measure();
    Vec5 desired = Vec5::Zero();
    desired[1] = (k % 500 < 250) ? 0.0 : 80.0 * (state.q[1] - 0.3);  // a spring, sometimes stiff
    g_counting = true;
    estimator.step(m, 0.003, state);
    wecc.step(state, desired, 0.003, out);
    g_counting = false;
    command = out.motor_torque;
    ++ticks;
  }
  EXPECT_EQ(g_allocations.load(), 0) << "over " << ticks << " ticks";
}

// The elastic (infeasible) path and the fallbacks too.
TEST(NoAllocation, WeccOnConflictingAndInvalidTicksAllocatesNothing) {
  WeccConfig config;
  config.rotor_inertia = testing::kRotorInertia;
  Wecc wecc(config);
  std::mt19937_64 rng(8);
  WeccOutput out;
  int infeasible = 0;
  for (int k = 0; k < 2000; ++k) {
    testing::RandomTick t = testing::random_tick(rng, config.limits, k % 3 == 0);
    if (k % 97 == 0) t.state.tau_int[2] = std::nan("");
    g_counting = true;
    wecc.step(t.state, t.tau_int_desired, 0.003, out);
    g_counting = false;
    infeasible += !out.feasible;
  }
  EXPECT_GT(infeasible, 100);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace exodyad::control
