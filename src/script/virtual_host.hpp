#pragma once
// A ProtocolHost with a virtual clock and no physics: wait_until jumps the clock, ramps are
// instantaneous, user A's heel strikes come every stride_time. It records every call, so tests
// can check what a protocol asked of the engine, and `exodyad check` runs protocols on it.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "script/protocol_host.hpp"

namespace exodyad::script {

class VirtualHost : public ProtocolHost {
 public:
  struct Options {
    SafetyLimits limits;
    // s between heel strikes of each user's left leg (the first at stride_time): 2.4 s is the
    // stride of the paper's user A in the simulator (sim::UserProfile; roughly 1.8..2.6 s at
    // 0.8 km/h); 0 = nobody walks.
    double stride_time = 2.4;
    double cancel_at = std::numeric_limits<double>::infinity();  // cancelled() from this time on
    std::vector<std::string> answers;  // prompt answers in order when asked ("" after them)
    bool operator_aborts = false;      // prompts asked of the operator return nullopt
  };

  struct Call {
    enum class Kind { BeginProtocol, BeginTrial, EndTrial, BeginRest, Prompt, Mark };
    Kind kind;
    double time;
    std::string text;                    // trial name, prompt text, mark label
    TrialEnd end = TrialEnd::Completed;  // EndTrial
    std::optional<TrialSpec> trial;      // BeginTrial
    bool asked = false;                  // Prompt: waited for the operator
  };

  VirtualHost() : VirtualHost(Options{}) {}
  explicit VirtualHost(Options options);

  const std::vector<Call>& calls() const { return calls_; }
  int count(Call::Kind kind) const;
  const SafetyLimits& applied_limits() const { return applied_; }  // from begin_protocol

  // What live_state() starts from (tests set gait, angles, tau_int_rms); time, trial, the
  // coupling gains (the trial's target: no ramps here) and heel strikes are filled in.
  LiveState base_state;

  const SafetyLimits& hardware_limits() const override { return options_.limits; }
  void begin_protocol(const ProtocolInfo& info, const SafetyLimits& limits) override;
  double now() const override { return now_; }
  void wait_until(double t) override;
  void begin_trial(const TrialSpec& trial) override;
  void end_trial(TrialEnd how) override;
  void begin_rest(double duration) override;
  std::optional<std::string> prompt(const std::string& text, bool wait_for_operator) override;
  void mark(const std::string& label) override;
  LiveState live_state() const override;
  std::uint64_t heel_strikes_of_a() const override;
  bool cancelled() const override { return now_ >= options_.cancel_at; }

 private:
  Options options_;
  SafetyLimits applied_;
  std::vector<Call> calls_;
  double now_ = 0;
  std::optional<TrialSpec> trial_;
  double trial_start_ = 0;
  std::size_t answered_ = 0;
};

}  // namespace exodyad::script
