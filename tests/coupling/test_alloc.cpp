// step() allocates nothing: the global operator new of this test binary counts while armed.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "counting_new.hpp"
#include "helpers.hpp"

namespace {
char* volatile g_sink = nullptr;
}  // namespace

namespace exodyad::coupling::testing {
namespace {

TEST(Allocation, StepAllocatesNothingInAnyMode) {
  // The counter itself works.
  volatile std::size_t size = 64;
  g_counting = true;
  {
    std::vector<char> probe(size);
    g_sink = probe.data();
  }
  g_counting = false;
  ASSERT_EQ(g_allocations.exchange(0), 1);

  CouplingLimits lim;
  Coupling c(lim);
  CouplingOutput out;
  CouplingSettings s;
  s.space = Space::Joint;
  s.gains.joint.K << 60, 10, 60, 10;
  s.gains.joint.C << 2, 1, 2, 1;
  s.gains.task.K << 300, 200;
  s.gains.task.C << 20, 10;
  const Vec5 qa = vec5(0.1, 0.6, 0.3, -0.1, 0.2), qb = vec5(0, 0.3, 0.1, 0.2, 0.5);
  const Vec5 qda = vec5(0, 1, -1, 0.5, 0.2), qdb = vec5(0, -0.5, 0.3, 0.1, 0);
  CouplingInput a = task_input(Support::LeftStance, qa, qda);
  CouplingInput b = task_input(Support::LeftStance, qb, qdb);
  const auto run = [&](int ticks) {
    g_counting = true;
    for (int n = 0; n < ticks; ++n) {
      a.gait.contact = (n / 100) % 3 ? model::Contact::LeftStance : model::Contact::DoubleStance;
      c.step(a, b, kDt, out);
    }
    g_counting = false;
  };
  c.set_target(s);
  run(500);  // joint, ramping in
  s.space = Space::Task;
  c.set_target(s);
  run(1000);  // through zero into task space, fades
  s.direction = Direction::Asymmetric;
  s.competitive_enabled = true;
  s.gains_b.task.K << -100, 50;
  c.set_target(s);
  run(500);  // tank in use
  EXPECT_GT(out.tau_b.norm(), 0.0);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace exodyad::coupling::testing
