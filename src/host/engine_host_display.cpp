// EngineHost's visual feedback: the display server's FeedbackSource, read from the
// engine's snapshot on the display thread, and the simulated user's copy of the displayed path.
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "display/feedback.hpp"
#include "display/reference_trajectory.hpp"
#include "host/engine_host.hpp"
#include "host/engine_host_feedback.hpp"
#include "model/model.hpp"
#include "sim/sim_dyad.hpp"

namespace exodyad::script {

EngineHost::Feedback::Feedback(const std::filesystem::path& reference_file, bool needed,
                               engine::TickProbe* inner)
    : inner_(inner) {
  if (!needed) return;
  if (reference_file.empty())
    throw display::ReferenceError(
        "visual feedback: the hardware description names no reference trajectory "
        "(feedback_reference) and none is installed");
  recorded_ = display::ReferenceTrajectory::load(reference_file);
}

EngineHost::Feedback::~Feedback() = default;

void EngineHost::Feedback::attach(engine::Engine& engine) {
  engine_ = &engine;
  for (int i = 0; i < engine::kExos; ++i)
    data_[i] = std::make_unique<model::ModelData>(engine.model(i));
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
  if (engine_ == nullptr || engine_->simulated_dyad() == nullptr) return;
  sim::VisualReference v;
  v.leg = f.leg;
  for (int i = 0; i < sim::VisualReference::kSamples; ++i) {
    v.ankle[static_cast<std::size_t>(i)] = reference->points[static_cast<std::size_t>(i)];
    // The walker refuses a target at the hip joint; a recorded ankle path never is.
    if (!v.ankle[static_cast<std::size_t>(i)].allFinite() ||
        v.ankle[static_cast<std::size_t>(i)].norm() < 1e-3)
      return;
  }
  deliver(Pending::kSet, user_, v);
}

void EngineHost::Feedback::end() {
  int user = -1;
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!reference_) return;
    reference_.reset();
    user = user_;
  }
  if (engine_ != nullptr && engine_->simulated_dyad() != nullptr)
    deliver(Pending::kClear, user, sim::VisualReference{});
}

// To the walker on the thread that runs the ticks: at once in stepped mode (the caller is that
// thread, between ticks), else through the mailbox the loop thread empties in after_read().
void EngineHost::Feedback::deliver(Pending kind, int user, const sim::VisualReference& v) {
  if (engine_->stepped()) {
    apply(kind, user, v);
    return;
  }
  for (int i = 0; i < 2000 && pending_.load(std::memory_order_acquire) != Pending::kNone; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (pending_.load(std::memory_order_acquire) != Pending::kNone) return;  // loop not ticking
  visual_ = v;
  visual_user_ = user;
  pending_.store(kind, std::memory_order_release);
}

void EngineHost::Feedback::apply(Pending kind, int user, const sim::VisualReference& v) {
  sim::SimDyad* dyad = engine_->simulated_dyad();
  if (dyad == nullptr || user < 0) return;
  sim::Walker& walker = dyad->exo(user).walker();
  try {
    if (kind == Pending::kSet) walker.set_visual_reference(v);
    if (kind == Pending::kClear) walker.clear_visual_reference();
  } catch (const std::invalid_argument&) {
    // Checked before it was sent; a simulated user who cannot see it simply walks on.
  }
}

void EngineHost::Feedback::after_buses_up(engine::Engine& engine) {
  if (inner_ != nullptr) inner_->after_buses_up(engine);
}

void EngineHost::Feedback::after_read(int exo, devices::X2Reading& reading) {
  if (exo == 0) {
    const Pending kind = pending_.load(std::memory_order_acquire);
    if (kind != Pending::kNone) {
      apply(kind, visual_user_, visual_);
      pending_.store(Pending::kNone, std::memory_order_release);
    }
  }
  if (inner_ != nullptr) inner_->after_read(exo, reading);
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
