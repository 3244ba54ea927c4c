// Same seed, same session: two stepped runs of the engine against the simulated dyad write
// identical trial and event files, byte for byte (session.json differs: it holds the wall-clock
// start time). A different seed gives different rows (so the comparison can fail).
#include <gtest/gtest.h>

#include "engine_session.hpp"

namespace exodyad::engine::testing {
namespace {

struct Files {
  std::string trial1, trial2, idle, events;
};

Files run_session(std::uint64_t seed) {
  LoggedSession session;
  Rig rig(sim_config(), session.writer.get(), nullptr, simulator(seed));
  rig.start();
  Engine& e = *rig.engine;
  session.begin_trial(1, "transparent");
  EXPECT_TRUE(e.begin_trial(1, "transparent", coupling::CouplingSettings{}));
  e.run_until(e.now() + 4);
  EXPECT_TRUE(e.end_trial());
  EXPECT_TRUE(e.wait_idle(5));
  EXPECT_TRUE(e.mark("between trials"));
  session.begin_trial(2, "soft");
  EXPECT_TRUE(e.begin_trial(2, "soft", joint_coupling(30, 4)));
  e.run_until(e.now() + 6);
  EXPECT_TRUE(e.set_coupling(joint_coupling(70, 10), log::ParamSource::Repl));
  e.run_until(e.now() + 3);
  EXPECT_TRUE(e.end_trial());
  EXPECT_TRUE(e.wait_idle(5));
  e.run_ticks(10);
  EXPECT_TRUE(session.writer->close());
  const auto& dir = session.dir();
  return {log::testing::slurp(trial_file(dir, 1)), log::testing::slurp(trial_file(dir, 2)),
          log::testing::slurp(dir / "idle.csv"), log::testing::slurp(dir / "events.csv")};
}

TEST(EngineDeterminism, SameSeedSameLogBytes) {
  const Files a = run_session(7), b = run_session(7), c = run_session(8);
  ASSERT_GT(a.trial1.size(), 100'000u);
  ASSERT_GT(a.trial2.size(), 100'000u);
  EXPECT_TRUE(a.trial1 == b.trial1);
  EXPECT_TRUE(a.trial2 == b.trial2);
  EXPECT_TRUE(a.idle == b.idle);
  EXPECT_TRUE(a.events == b.events);
  EXPECT_FALSE(a.trial2 == c.trial2);
}

}  // namespace
}  // namespace exodyad::engine::testing
