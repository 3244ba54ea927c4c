#pragma once
// Real-time set-up of the loop thread (docs/libraries.md, The machines): SCHED_FIFO
// and mlockall where permitted, and glibc's allocator told to keep its memory (so a locked,
// pre-faulted heap stays mapped). What was granted is reported in one line for the start-up
// output, e.g. "real-time: SCHED_FIFO 80 granted, memory locked" or
// "real-time: SCHED_OTHER (SCHED_FIFO 80 refused: Operation not permitted), memory locked".
#include <string>

#include "engine/dyad_config.hpp"

namespace exodyad::engine {

struct RealTimeGrant {
  bool fifo = false;  // the calling thread runs SCHED_FIFO at `priority`
  int priority = 0;
  bool memory_locked = false;
  std::string message;  // the start-up line
};

// For the calling thread (the loop thread). Never throws: refusals are reported.
RealTimeGrant make_thread_real_time(const RealTimeConfig& config);

// mallopt: keep freed memory mapped (trim and mmap thresholds, top pad), two arenas at most.
// Process-wide, idempotent.
void tune_allocator();

// Touches `bytes` of the calling thread's stack so its pages exist before the first tick (with
// memory locked they then stay resident).
void prefault_stack(std::size_t bytes = 256 * 1024);

}  // namespace exodyad::engine
