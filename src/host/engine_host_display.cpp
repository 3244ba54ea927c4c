// EngineHost's visual feedback: the display server's FeedbackSource, read from the engine's
// snapshot on the display thread, and the simulated user's copy of the displayed path.
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "display/feedback.hpp"
#include "display/reference_trajectory.hpp"
#include "host/engine_host.hpp"
#include "host/engine_host_feedback.hpp"
#include "model/model.hpp"
#include "sim/sim_dyad.hpp"

namespace exodyad::script {

EngineHost::Feedback::Feedback(const std::filesystem::path& reference_file, bool needed) {
  if (!needed) return;
  if (reference_file.empty())
    throw display::ReferenceError(
        "visual feedback: the hardware description names no reference trajectory "
        "(feedback_reference) and none is installed");
  recorded_ = display::ReferenceTrajectory::load(reference_file);
}

EngineHost::Feedback::~Feedback() = default;

void EngineHost::Feedback::attach(engine::Engine& engine, backends::SimulatedBackend* simulated) {
  engine_ = &engine;
  simulated_ = simulated;
  for (int i = 0; i < engine::kExos; ++i)
    data_[i] = std::make_unique<model::ModelData>(engine.model(i));
}

sim::SimulatedExo* EngineHost::Feedback::simulated_user(int user) {
  if (simulated_ == nullptr || simulated_->dyad() == nullptr || user < 0) return nullptr;
  return &simulated_->dyad()->exo(user);
}

void EngineHost::Feedback::begin(const TrialSpec& trial) {
  if (!trial.feedback || !recorded_) return;
  const VisualFeedback& f = *trial.feedback;
  auto reference =
      display::make_display_reference(*recorded_, f.leg, f.scale, sim::VisualReference::kSamples);
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    reference_ = reference;
    user_ = f.user == User::A ? 0 : 1;
    leg_ = f.leg;
    duration_ = trial.duration;
  }
  sim::SimulatedExo* plant = simulated_user(user_);
  if (plant == nullptr) return;
  sim::VisualReference v;
  v.leg = f.leg;
  for (int i = 0; i < sim::VisualReference::kSamples; ++i)
    v.ankle[static_cast<std::size_t>(i)] = reference->points[static_cast<std::size_t>(i)];
  try {
    plant->show_visual_reference(v);
  } catch (const std::invalid_argument&) {
    // The walker refuses a target at the hip joint, which a recorded ankle path never is: a
    // simulated user who cannot see it simply walks on.
  }
}

void EngineHost::Feedback::end() {
  int user = -1;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!reference_) return;
    reference_.reset();
    user = user_;
  }
  if (sim::SimulatedExo* plant = simulated_user(user)) plant->clear_visual_reference();
}

bool EngineHost::Feedback::latest(display::FeedbackFrame& out) {
  if (engine_ == nullptr) return false;
  const engine::Snapshot s = engine_->snapshot();
  if (s.version == 0) return false;
  int user = 0;
  model::Leg leg = model::Leg::Left;
  double duration = 0;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    out.reference = reference_;
    user = user_;
    leg = leg_;
    duration = duration_;
  }
  out.t = s.time;
  out.trial = s.trial != 0 ? s.trial_name : "";
  out.time_left = s.trial != 0 && out.reference ? std::max(0.0, duration - s.trial_time)
                                                : std::numeric_limits<double>::quiet_NaN();
  out.leg = leg;
  out.phase = std::numeric_limits<double>::quiet_NaN();
  model::Vec5 q, qd;
  for (int i = 0; i < 5; ++i) {
    q[i] = s.exo[user].q[static_cast<std::size_t>(i)];
    qd[i] = s.exo[user].qd[static_cast<std::size_t>(i)];
  }
  out.ankle_valid = s.started_up && q.allFinite() && qd.allFinite();
  if (out.ankle_valid) {
    model::PointKinematics k;
    model::ankle_from_hip(engine_->model(user), *data_[user], leg, q, qd, k);
    out.ankle = k.r;
  }
  return true;
}

}  // namespace exodyad::script
