// What stands between start-up and torque on real exos, on the simulated dyad driven as real
// exos are (TorqueStart::kAsk) on the stepped clock: the button test, the torque prompt that only
// 'yes' answers, and the operator's `clear`. The operator is a probe that does what the terminal
// last asked (press, release, hold the dead-man switch again), with the answers to the prompts
// on a pipe; the session folder says what happened and when.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "hardware/hardware.hpp"
#include "host/engine_host.hpp"
#include "host/session_test_support.hpp"
#include "log/event.hpp"
#include "script/protocol_runner.hpp"
#include "script/script_test_support.hpp"

namespace exodyad::script {
namespace {

using test::of_kind;
using test::read_events;
using test::TempDir;

// The operator's hands on both handles, following the instructions the host printed last:
// "button test: exo A: press the e-stop (red button)" presses it, "release ..." releases it, and
// a dead-man switch the tool saw released is held again at once (unless `regrab` says no).
class Operator final : public engine::TickProbe {
 public:
  explicit Operator(const std::ostringstream& terminal) : terminal_(terminal) {}
  void after_read(int exo, devices::X2Reading& reading) override {
    if (exo == 0) follow();
    if (!idle) {
      reading.dead_man_held = dead_man_held[exo];
      reading.estop_pressed = estop_pressed[exo];
    }
  }
  bool idle = false;  // does nothing (the readings stay the simulated user's)
  std::array<bool, 2> regrab{true, true};
  std::array<bool, 2> dead_man_held{true, true}, estop_pressed{false, false};

 private:
  void follow() {
    const std::string all = terminal_.str();
    for (std::size_t eol; (eol = all.find('\n', read_)) != std::string::npos; read_ = eol + 1) {
      const std::string line = all.substr(read_, eol - read_);
      if (line.rfind("button test: exo ", 0) != 0) continue;
      const int exo = line.compare(17, 1, "A") == 0 ? 0 : 1;
      const bool estop = line.find("e-stop") != std::string::npos;
      const bool press = line.find(": press the ") != std::string::npos;
      const bool release = line.find(": release") != std::string::npos;
      if (estop && (press || release)) estop_pressed[exo] = press;
      if (!estop && (press || release)) dead_man_held[exo] = press;
      if (!estop && line.ends_with("dead-man switch released") && regrab[exo])
        dead_man_held[exo] = true;
    }
  }
  const std::ostringstream& terminal_;
  std::size_t read_ = 0;  // what of the terminal was read
};

// A host on the simulated dyad that starts as on real exos, its operator's answers on a pipe.
struct AskedRun {
  TempDir dir;
  std::ostringstream out;
  Operator hands{out};
  int answers[2] = {-1, -1};
  std::unique_ptr<EngineHost> host;

  explicit AskedRun(const std::string& typed, double button_timeout = 60) {
    test::enter_source_dir();
    EXPECT_EQ(::pipe(answers), 0);
    EXPECT_EQ(::write(answers[1], typed.data(), typed.size()), static_cast<ssize_t>(typed.size()));
    ::close(answers[1]);  // then the end of input
    EngineHostOptions o;
    o.clock = engine::ClockKind::kStepped;
    o.session.out_dir = dir.path() / "session";
    o.out = &out;
    o.input_fd = answers[0];
    o.probe = &hands;
    o.torque_start = TorqueStart::kAsk;
    o.button_test_timeout = button_timeout;
    host = std::make_unique<EngineHost>(load_hardware("hw/sim-dyad.lua"), std::move(o));
  }
  ~AskedRun() {
    host->finish();
    ::close(answers[0]);
  }
  std::vector<log::Event> events() const { return read_events(dir.path() / "session"); }
};

const log::Event* first_with(const std::vector<log::Event>& ev, const std::string& text) {
  for (const log::Event& e : ev)
    if (std::string(e.text).find(text) != std::string::npos) return &e;
  return nullptr;
}

TEST(OperatorStart, TheButtonTestSeesEachPressAndReleaseAndTorqueWaitsForYes) {
  // 'yes' while the button test's e-stop faults are latched is refused; 'clear' clears them
  // (both dead-man switches held, both e-stops off); then 'yes'.
  AskedRun r("yes\nmaybe\nclear\nyes\n");
  ASSERT_NO_THROW(r.host->start()) << r.out.str();
  const std::string shown = r.out.str();
  for (const char* exo : {"A", "B"})
    for (const char* step :
         {": release (it is pressed) the dead-man switch (green button)",
          ": press the dead-man switch (green button)",
          ": release the dead-man switch (green button)", ": press the e-stop (red button)",
          ": release the e-stop (red button)", ": e-stop pressed", ": e-stop released"})
      EXPECT_NE(shown.find(std::string("button test: exo ") + exo + step), std::string::npos)
          << exo << step << "\n"
          << shown;
  EXPECT_NE(shown.find("button test passed"), std::string::npos);
  EXPECT_NE(shown.find("enable torque?"), std::string::npos);
  EXPECT_NE(shown.find("faults are latched (emergency_stop): 'clear' first"), std::string::npos)
      << shown;
  EXPECT_NE(shown.find("type 'yes' to enable torque"), std::string::npos) << shown;
  EXPECT_NE(shown.find("faults cleared (emergency_stop)"), std::string::npos) << shown;
  EXPECT_TRUE(r.host->engine().snapshot().torque_enabled);
  r.host->finish();

  const std::vector<log::Event> ev = r.events();
  for (const char* exo : {"A", "B"})
    for (const char* seen : {" dead-man switch released", " dead-man switch pressed",
                             " e-stop pressed", " e-stop released"})
      EXPECT_NE(first_with(ev, std::string("button test: exo ") + exo + seen), nullptr)
          << exo << seen;
  // The torque is asked for after the button test, and enabled after the last answer, 'yes'.
  const log::Event* passed = first_with(ev, "button test passed");
  const log::Event* cleared = first_with(ev, "faults cleared by the operator");
  const log::Event* enabled = first_with(ev, "torque enable requested");
  ASSERT_NE(passed, nullptr);
  ASSERT_NE(cleared, nullptr);
  ASSERT_NE(enabled, nullptr);
  const std::vector<const log::Event*> answers = of_kind(ev, log::EventKind::Answer);
  ASSERT_EQ(answers.size(), 4u);
  EXPECT_STREQ(answers.back()->text, "yes");
  EXPECT_LE(passed->tick, answers.front()->tick);
  EXPECT_LE(cleared->tick, enabled->tick);
  EXPECT_GE(enabled->tick, answers.back()->tick);
  EXPECT_EQ(of_kind(ev, log::EventKind::Fault).size(), 2u);  // one e-stop press per exo
}

TEST(OperatorStart, ClearIsRefusedWhileADeadManSwitchIsReleasedAndAbortEnablesNothing) {
  AskedRun r("clear\nyes\nabort\n");
  r.hands.regrab[1] = false;  // user B keeps the hand off the dead-man switch
  EXPECT_THROW(r.host->start(), HostError);
  EXPECT_TRUE(r.host->torque_declined());
  EXPECT_NE(r.host->failure().find("'abort' at the torque prompt"), std::string::npos)
      << r.host->failure();
  const std::string shown = r.out.str();
  EXPECT_NE(shown.find("clear refused: exo B: dead_man still holds"), std::string::npos) << shown;
  EXPECT_NE(shown.find("dead-man A held, B RELEASED"), std::string::npos) << shown;
  EXPECT_FALSE(r.host->engine().snapshot().torque_enabled);
  r.host->finish();
  const std::vector<log::Event> ev = r.events();
  EXPECT_NE(first_with(ev, "command clear_faults refused: exo B: dead_man still holds"), nullptr);
  EXPECT_NE(first_with(ev, "torque not enabled"), nullptr);
  EXPECT_EQ(first_with(ev, "torque enable requested"), nullptr);
}

TEST(OperatorStart, AButtonNotSeenWithinTheTimeoutEndsTheStartWithTorqueOff) {
  AskedRun r("yes\n", 2.0);
  r.hands.idle = true;  // nobody at the handles: the simulated dead-man switch stays held
  try {
    r.host->start();
    ADD_FAILURE() << "started";
  } catch (const HostError& e) {
    EXPECT_NE(std::string(e.what()).find("button test failed: exo A's dead-man switch was not "
                                         "seen released within 2 s"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(r.host->torque_declined());
  EXPECT_FALSE(r.host->engine().snapshot().torque_enabled);
  EXPECT_EQ(r.out.str().find("enable torque?"), std::string::npos);
  r.host->finish();
  EXPECT_NE(first_with(r.events(), "button test failed"), nullptr);
}

TEST(OperatorStart, TheEndOfInputAtTheTorquePromptEnablesNothing) {
  AskedRun r("");
  EXPECT_THROW(r.host->start(), HostError);
  EXPECT_TRUE(r.host->torque_declined());
  EXPECT_NE(r.host->failure().find("no answer at the torque prompt"), std::string::npos);
  EXPECT_FALSE(r.host->engine().snapshot().torque_enabled);
}

TEST(OperatorStart, UnattendedSkipsTheTestAndThePromptAndSaysSo) {
  AskedRun r("");
  r.host.reset();
  EngineHostOptions o;
  o.clock = engine::ClockKind::kStepped;
  o.session.out_dir = r.dir.path() / "unattended";
  o.out = &r.out;
  o.torque_start = TorqueStart::kUnattended;
  r.host = std::make_unique<EngineHost>(load_hardware("hw/sim-dyad.lua"), std::move(o));
  r.host->start();
  EXPECT_TRUE(r.host->engine().snapshot().torque_enabled);
  EXPECT_EQ(r.out.str().find("button test:"), std::string::npos) << r.out.str();
  EXPECT_NE(r.out.str().find("torque enabled unattended"), std::string::npos);
  r.host->finish();
  EXPECT_NE(first_with(read_events(r.dir.path() / "unattended"), "torque enabled unattended"),
            nullptr);
}

}  // namespace
}  // namespace exodyad::script
