#pragma once
// What a protocol run asks of the engine. The protocol scheduler (protocol_runner.hpp) calls a
// ProtocolHost from the script thread, in protocol order; the engine step implements it over the
// real-time loop (parameter changes through its bounded queue, applied between ticks with the
// coupling layer's ramps). VirtualHost (virtual_host.hpp) implements it with a virtual clock and
// no physics, for tests and for `exodyad check`, and for the dry run before every real run.
//
// Everything is SI here; the script layer converted the therapist's units at the edge.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "coupling/settings.hpp"
#include "model/gait.hpp"
#include "script/limits.hpp"

namespace exodyad::script {

enum class User : std::uint8_t { A, B };

// The paper's visual feedback (unidirectional condition): one user sees the desired and the
// actual position of one ankle in a hip-centred frame; the desired trajectory is a recorded
// ankle motion whose displacement is scaled by `scale` (1.35, 1.20 = +35 % horizontally, +20 %
// vertically, as in the paper). The engine step chooses the recorded reference.
struct VisualFeedback {
  User user = User::A;
  model::Leg leg = model::Leg::Left;
  model::Vec2 scale = model::Vec2::Ones();  // factors (x horizontal, y vertical)
};

struct TrialSpec {
  int index = 0;            // 1, 2, ... in protocol order
  std::string name;         // unique in the protocol, [A-Za-z0-9_.-]: names the trial's log
  std::string description;  // may be empty
  double duration = 0;      // s
  coupling::CouplingSettings coupling;  // validated against the effective limits
  std::string coupling_summary;  // therapists' units: "joint, bidirectional, K 30 Nm/rad, ..."
  std::optional<VisualFeedback> feedback;
  int discard_cycles = 2;     // gait cycles of user A the analysis skips (the paper: 2)
  bool has_callback = false;  // each= given: called on the script thread every `every` s
  double every = 0;           // s
  std::string where;          // "protocols/conditions/soft.lua:9": the trial{} call
};

enum class TrialEnd : std::uint8_t {
  Completed,  // its duration elapsed
  Stopped,    // its each= callback returned false
  Error,      // a Lua error in its each= callback (the run then ends with that error)
  Cancelled,  // Ctrl-C (cancelled()) or the operator aborted at a prompt
};
const char* to_string(TrialEnd how);

struct ProtocolInfo {
  std::string name;         // protocol{ name = } or the file's stem
  std::string description;  // may be empty
  std::string file;         // display path of the protocol file
  std::string where;        // "file:line" of protocol{...}, "" if the protocol has none
  int discard_cycles = 2;   // default of its trials
};

// What state() shows a protocol, SI.
struct UserLiveState {
  model::GaitState gait;
  Vec4 q = Vec4::Zero();            // rad, [hip_L, knee_L, hip_R, knee_R]
  Vec4 tau_int_rms = Vec4::Zero();  // Nm, RMS of the measured interaction torque, last second
  coupling::Gains coupling;         // gains of the channel acting on this user, applied (ramped)
  std::uint64_t heel_strikes = 0;   // of this user's left leg since the session began
  // The handle of this user's exo: "held", "released" or "none" (no dead-man switch configured);
  // "pressed", "released" or "none".
  std::string dead_man = "held", estop = "released";
};

struct LiveState {
  double time = 0;        // s, now()
  std::string trial;      // the current trial's name, "" between trials
  double trial_time = 0;  // s since the current trial began
  UserLiveState a, b;
  std::vector<std::string> faults;  // the latched faults' names (exodyad-safety(7)), any exo
};

class ProtocolHost {
 public:
  virtual ~ProtocolHost() = default;

  // The hardware description's limits: what a protocol may tighten, never loosen.
  virtual const SafetyLimits& hardware_limits() const = 0;

  // Once, before the first call that reaches the engine (trial, rest, prompt, mark,
  // wait_cycles): the protocol and its effective limits (the hardware's, tightened by the
  // protocol), for the supervisor, WECC's bounds and the coupling's limits.
  virtual void begin_protocol(const ProtocolInfo& info, const SafetyLimits& limits) = 0;

  // s since the session began, on the engine's clock (virtual in stepped mode).
  virtual double now() const = 0;

  // Returns when now() >= t: stepped mode runs the engine's ticks until t (deterministic),
  // real-time mode sleeps. Returns early once cancelled() is true.
  virtual void wait_until(double t) = 0;

  // Starts a trial: its log, its visual feedback, the coupling target (ramped in by the coupling
  // layer). The scheduler then waits out its duration.
  virtual void begin_trial(const TrialSpec& trial) = 0;
  // Ends the current trial: the coupling ramps back to none (transparency) before this returns,
  // and the trial's log is closed. Called exactly once after every begin_trial, also on a Lua
  // error in the trial's callback and on cancellation.
  virtual void end_trial(TrialEnd how) = 0;

  // A rest of `duration` s begins (transparency: no coupling between trials); for the event log.
  virtual void begin_rest(double duration) = 0;

  // wait_for_operator: shows the text and waits for the operator's answer (Enter = ""); returns
  // nullopt if the operator aborted (the run then ends, Cancelled). Without it (--yes), logs the
  // prompt as answered automatically and returns "" at once.
  virtual std::optional<std::string> prompt(const std::string& text, bool wait_for_operator) = 0;

  // An event in the session's log.
  virtual void mark(const std::string& label) = 0;

  virtual LiveState live_state() const = 0;

  // Heel strikes of user A's left leg since the session began: one per gait cycle.
  virtual std::uint64_t heel_strikes_of_a() const = 0;

  // The operator asked to stop (Ctrl-C): the scheduler ends the trial and the run.
  virtual bool cancelled() const = 0;

  // A file the protocol include()d, as it was loaded (display path and text), for the
  // session's record; hosts that keep no record ignore it.
  virtual void included(const std::string& /*file*/, const std::string& /*text*/) {}
};

}  // namespace exodyad::script
