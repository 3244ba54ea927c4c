// The backends as the engine sees them (open, the buses, lockstep) and as their creator sees
// them (the simulated dyad behind the simulated backend's buses).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>

#include "backends/simulated_backend.hpp"
#include "backends/socketcan_backend.hpp"
#include "engine/clock.hpp"

namespace exodyad::backends {
namespace {

using ::testing::HasSubstr;

engine::DyadConfig sim_config() {
  return simulated_dyad_defaults(EXODYAD_SOURCE_DIR "/hw/x2.urdf");
}

TEST(SimulatedBackend, BuildsTheDyadOnlyWhenOpenedOnTheEnginesClock) {
  const engine::DyadConfig c = sim_config();
  SimulatorSettings s;
  s.seed = 7;
  SimulatedBackend b(c, s);
  EXPECT_TRUE(b.lockstep());
  EXPECT_EQ(b.dyad(), nullptr) << "nothing is built before start-up opens the buses";
  EXPECT_THAT(b.describe(), HasSubstr("seed 7"));
  engine::SteppedClock clock(std::chrono::nanoseconds(c.period_ns()),
                             engine::Time{} + std::chrono::seconds(5));
  ASSERT_EQ(b.open(clock), "");
  ASSERT_NE(b.dyad(), nullptr);
  EXPECT_EQ(b.dyad()->config().seed, 7u);
  // The IMU has its own channel by default: the engine gets its end of both.
  EXPECT_NE(b.imu(0), nullptr);
  EXPECT_NE(b.imu(1), &b.main(1));
}

TEST(SimulatedBackend, RefusesWhatTheSimulatedDyadCannotRun) {
  engine::DyadConfig c = sim_config();
  c.exo[1].hw.can_interface = "can0";
  try {
    SimulatedBackend b(c, SimulatorSettings{});
    ADD_FAILURE() << "a real interface on the simulated dyad was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("dyad: exo B: can_interface: the dyad is simulated"));
  }
  // A plant's URDF that does not load is the start-up's failure, named as the simulator's.
  SimulatorSettings s;
  s.plant[0].urdf = "/nonexistent/x2.urdf";
  SimulatedBackend b(sim_config(), s);
  engine::SteppedClock clock(std::chrono::nanoseconds(sim_config().period_ns()));
  EXPECT_THAT(b.open(clock), HasSubstr("simulated dyad: "));
  EXPECT_EQ(b.dyad(), nullptr);
}

TEST(SocketCanBackend, NamesTheInterfaceThatIsNotThere) {
  engine::DyadConfig c = sim_config();
  c.exo[0].hw.can_interface = "exodyad-none0";
  c.exo[1].hw.can_interface = "exodyad-none1";
  for (engine::ExoConfig& e : c.exo) e.hw.imu.separate_channel = false;
  auto b = make_socketcan_backend(c);
  EXPECT_FALSE(b->lockstep());
  engine::SteppedClock clock(std::chrono::nanoseconds(c.period_ns()));
  EXPECT_THAT(b->open(clock), HasSubstr("exo A: can_interface 'exodyad-none0': "));
  c.exo[1].hw.can_interface = "simulated";
  EXPECT_THROW(make_socketcan_backend(c), std::invalid_argument);
}

}  // namespace
}  // namespace exodyad::backends
