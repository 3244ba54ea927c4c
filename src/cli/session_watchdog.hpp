#pragma once
// The session's watchdog: what makes Ctrl-C and SIGTERM work when the script thread does not
// come back (a protocol, its checks or a REPL command stuck where the sandbox cannot stop it).
//
// The signal handlers only set flags (EngineHost::interrupt, the REPL's flags) and count the
// signal (script::note_signal). The script thread shows it is alive by passing through a host
// (script::note_script_alive: every wait, prompt poll and REPL round). After a signal the
// watchdog gives it `grace` s to do so. If it does not:
//   - before a session exists (the protocol's checks): nothing was started; the process exits;
//   - with a session (attach()): the loop is asked to ramp the coupling out by itself
//     (Engine::request_transparency: an open trial ends, as at its planned end) and the operator
//     is told; after the ramp's bound (supervisor.abort_ramp_timeout) or at the next signal, the
//     session is closed without the script thread (EngineHost::abandon: real time: the loop's
//     orderly stop of both exos; the log closed) and the process exits.
// The exit status is 130 (interrupted), the terminal is restored first. A script thread that
// comes back in the meantime ends the watch: the run goes on as the signal said.
#include <atomic>
#include <iosfwd>
#include <thread>

#include "host/engine_host.hpp"

namespace exodyad::cli {

class SessionWatchdog {
 public:
  struct Options {
    double grace = 2.0;  // s of wall time the script thread has to come back after a signal
    double poll = 0.02;  // s between two looks
    std::ostream* err = nullptr;  // the operator's messages; nullptr: std::cerr
    int exit_status = 130;
  };
  explicit SessionWatchdog(Options options);
  ~SessionWatchdog();  // ends the watch (joins its thread)
  SessionWatchdog(const SessionWatchdog&) = delete;
  SessionWatchdog& operator=(const SessionWatchdog&) = delete;

  // The session to close if the script thread is stuck; before detach() or destruction, the
  // host must stay alive.
  void attach(script::EngineHost& host) { host_.store(&host); }
  void detach() { host_.store(nullptr); }
  // attach() for the lifetime of this object: declare it after the host, so it goes first.
  class Attachment {
   public:
    Attachment(SessionWatchdog& w, script::EngineHost& host) : w_(w) { w_.attach(host); }
    ~Attachment() { w_.detach(); }
    Attachment(const Attachment&) = delete;
    Attachment& operator=(const Attachment&) = delete;

   private:
    SessionWatchdog& w_;
  };

 private:
  void watch();
  [[noreturn]] void exit_now(const char* why);

  Options options_;
  std::atomic<script::EngineHost*> host_{nullptr};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace exodyad::cli
