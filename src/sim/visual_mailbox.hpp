#pragma once
// The way from whoever shows a reference path (the visual-feedback page's producer) to the
// simulated user who sees it: a bounded queue between two threads, drained by the plant at the
// start of its control period (SimulatedExo::step), so the walker is only ever touched on the
// plant's thread. The producer never waits for the plant; the plant never waits for the
// producer (it tries the lock and, if the producer holds it, takes the messages one period
// later). A full mailbox keeps the newest: the oldest message is dropped and counted.
#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>

#include "sim/walker.hpp"

namespace exodyad::sim {

class VisualMailbox {
 public:
  static constexpr int kCapacity = 4;

  // Producer (any one thread).
  void post_show(const VisualReference& reference) { post(true, &reference); }
  void post_clear() { post(false, nullptr); }
  // Messages that a newer one pushed out before the plant took them, since construction.
  std::uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }

  // Consumer (the plant's thread): hands every queued message to the walker, oldest first. The
  // references were checked when they were posted, so the walker accepts them.
  void deliver_to(Walker& walker) {
    if (!pending_.load(std::memory_order_acquire)) return;
    const std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    for (; count_ > 0; --count_, head_ = (head_ + 1) % kCapacity) {
      const Message& m = ring_[static_cast<std::size_t>(head_)];
      if (m.show) {
        walker.set_visual_reference(m.reference);
      } else {
        walker.clear_visual_reference();
      }
    }
    pending_.store(false, std::memory_order_release);
  }

 private:
  struct Message {
    bool show = false;
    VisualReference reference;
  };

  void post(bool show, const VisualReference* reference) {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (count_ == kCapacity) {
      head_ = (head_ + 1) % kCapacity;
      --count_;
      dropped_.fetch_add(1, std::memory_order_relaxed);
    }
    Message& m = ring_[static_cast<std::size_t>((head_ + count_) % kCapacity)];
    m.show = show;
    if (reference != nullptr) m.reference = *reference;
    ++count_;
    pending_.store(true, std::memory_order_release);
  }

  std::mutex mutex_;
  std::array<Message, kCapacity> ring_{};
  int head_ = 0, count_ = 0;  // guarded by mutex_
  std::atomic<bool> pending_{false};
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace exodyad::sim
