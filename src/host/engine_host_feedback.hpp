#pragma once
// Internal to the host layer: EngineHost's visual feedback (engine_host_display.cpp). One
// object is the display server's FeedbackSource (display thread: the engine's snapshot, the
// ankle from model::ankle_from_hip in ModelData of its own) and, on the simulated dyad, the
// producer of the displayed path for the simulated user who sees it (script thread: into that
// user's mailbox, sim::SimulatedExo::show_visual_reference, which the plant empties between two
// control periods).
#include <array>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>

#include "backends/simulated_backend.hpp"
#include "display/feedback.hpp"
#include "display/reference_trajectory.hpp"
#include "engine/engine.hpp"
#include "host/engine_host.hpp"

namespace exodyad::script {

class EngineHost::Feedback final : public display::FeedbackSource {
 public:
  // needed: a trial has feedback (the reference file is loaded now: a bad one fails the run
  // before anything moves).
  Feedback(const std::filesystem::path& reference_file, bool needed);
  ~Feedback() override;
  // Once the engine exists; simulated: its backend when it drives the simulated dyad, else
  // nullptr (nobody simulated sees the page).
  void attach(engine::Engine& engine, backends::SimulatedBackend* simulated);

  // Script thread.
  void begin(const TrialSpec& trial);
  void end();

  // Display thread.
  bool latest(display::FeedbackFrame& out) override;

 private:
  // The simulated user's plant, nullptr when there is none (real exos, before start-up).
  sim::SimulatedExo* simulated_user(int user);

  engine::Engine* engine_ = nullptr;
  backends::SimulatedBackend* simulated_ = nullptr;
  std::optional<display::ReferenceTrajectory> recorded_;
  std::array<std::unique_ptr<model::ModelData>, engine::kExos> data_;

  std::mutex mutex_;  // the display thread's view of the trial
  std::shared_ptr<const display::DisplayReference> reference_;
  int user_ = 0;
  model::Leg leg_ = model::Leg::Left;
  double duration_ = 0;
};

}  // namespace exodyad::script
