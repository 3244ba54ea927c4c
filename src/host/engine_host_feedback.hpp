#pragma once
// Internal to the host layer: EngineHost's visual feedback (engine_host_display.cpp). One
// object is both the display server's FeedbackSource (display thread: the engine's snapshot, the
// ankle from model::ankle_from_hip in ModelData of its own) and the engine's TickProbe (loop
// thread: hands the displayed path to the simulated user who sees it, between two ticks).
#include <array>
#include <atomic>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

#include "display/feedback.hpp"
#include "display/reference_trajectory.hpp"
#include "engine/engine.hpp"
#include "host/engine_host.hpp"
#include "sim/walker.hpp"

namespace exodyad::script {

class EngineHost::Feedback final : public display::FeedbackSource, public engine::TickProbe {
 public:
  // needed: a trial has feedback (the reference file is loaded now: a bad one fails the run
  // before anything moves). inner: the caller's probe, called after this one.
  Feedback(const std::filesystem::path& reference_file, bool needed, engine::TickProbe* inner);
  ~Feedback() override;
  void attach(engine::Engine& engine);  // once the engine exists

  // Script thread.
  void begin(const TrialSpec& trial);
  void end();

  // Display thread.
  bool latest(display::FeedbackFrame& out) override;

  // Loop thread.
  void after_buses_up(engine::Engine& engine) override;
  void after_read(int exo, devices::X2Reading& reading) override;

 private:
  enum class Pending : int { kNone, kSet, kClear };
  void deliver(Pending kind, int user, const sim::VisualReference& v);
  void apply(Pending kind, int user, const sim::VisualReference& v);

  engine::TickProbe* inner_ = nullptr;
  engine::Engine* engine_ = nullptr;
  std::optional<display::ReferenceTrajectory> recorded_;
  std::array<std::unique_ptr<model::ModelData>, engine::kExos> data_;

  std::mutex mutex_;  // the display thread's view of the trial
  std::shared_ptr<const display::DisplayReference> reference_;
  int user_ = 0;
  model::Leg leg_ = model::Leg::Left;
  double duration_ = 0;

  // The simulated walker's mailbox (script thread -> loop thread).
  std::atomic<Pending> pending_{Pending::kNone};
  sim::VisualReference visual_;
  int visual_user_ = -1;
};

}  // namespace exodyad::script
