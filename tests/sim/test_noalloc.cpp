// SimulatedExo::step allocates nothing after construction. This binary replaces the global
// operator new (Eigen's dynamic matrices and KDL's vectors go through it) and counts the calls
// made while counting is on.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "counting_new.hpp"
#include "sim_fixture.hpp"

namespace exodyad::sim {
namespace {

TEST(SimulatedExo, StepAllocatesNothing) {
  SimulatedExo exo(testing::default_config(3, 0.45), paper_user_b());
  exo.step(Vec4::Zero());
  g_counting = true;
  for (int i = 0; i < 2000; ++i) {  // 6 s: heel strikes, double stances, both supports
    exo.step(Vec4(1, -1, 2, 0.5));
    if (i == 500) exo.stick_strain_gauge(1);
    if (i == 900) exo.set_backpack_torque(20);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GE(exo.truth().heel_strikes, 4u);
}

}  // namespace
}  // namespace exodyad::sim
