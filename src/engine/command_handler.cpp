#include "engine/command_handler.hpp"

#include <cstdio>

namespace exodyad::engine {

bool CommandHandler::refuse(const Command& c, const char* reason, CommandTargets& t,
                            const TickLog::Stamp& at) {
  ++rejected_;
  std::snprintf(last_refusal_, sizeof last_refusal_, "%s", reason);
  char text[192];
  std::snprintf(text, sizeof text, "command %s refused: %s", to_string(c.kind), reason);
  t.log.event(log::EventKind::Info, at, text);
  return false;
}

// The coupling's new target (a trial's, or a change within one).
bool CommandHandler::set_target(const Command& c, CommandTargets& t, const TickLog::Stamp& at) {
  if (t.supervisor.latched_any() != 0)
    return refuse(c, "faults are latched: clear_faults first (the coupling stays off)", t, at);
  if (t.session_end.active()) return refuse(c, "the session is aborting", t, at);
  t.log.coupling_change(t.coupling.target(), c.coupling, c.source, at);
  t.coupling.set_validated_target(c.coupling);  // validated by the producer, same limits
  return true;
}

bool CommandHandler::clear_faults(const Command& c, const TickState& s, CommandTargets& t,
                                  CommandEffects& effects, const TickLog::Stamp& at) {
  if (t.supervisor.latched_any() == 0 && !t.torque.stopped(0) && !t.torque.stopped(1)) {
    t.log.event(log::EventKind::Info, at, "clear_faults: nothing to clear");
    return true;
  }
  char why[160] = {};
  if (fault_condition_holds(s, t, why, sizeof why)) return refuse(c, why, t, at);
  t.supervisor.clear();
  // Back to transparency: an exo that kept rendering keeps doing so; a stopped one stays
  // torque-off until enable_torque(). No setpoint of before the fault is reused.
  for (int i = 0; i < kExos; ++i) {
    if (!t.torque.stopped(i)) continue;
    effects.fault_reset[i] = s.reading[i].any_drive_fault;
    t.torque.clear_stopped(i);
  }
  t.coupling.set_validated_target(coupling::CouplingSettings{});
  t.coupling.reset();
  t.log.event(log::EventKind::Info, at,
              "faults cleared by the operator: transparency, coupling none (stopped exos: enable "
              "torque again)");
  return true;
}

bool CommandHandler::apply(const Command& c, const TickState& s, CommandTargets& t,
                           CommandEffects& effects) {
  const TickLog::Stamp at{s.time, s.tick, t.trial.index()};
  bool ok = true;
  switch (c.kind) {
    case CommandKind::kBeginTrial: {
      if (t.trial.open()) {
        char why[64];
        std::snprintf(why, sizeof why, "trial %d is still running", t.trial.index());
        return refuse(c, why, t, at);
      }
      const std::array<std::uint64_t, kExos> missing{s.reading[0].missing_total,
                                                     s.reading[1].missing_total};
      t.trial.begin(c.trial, c.text, s.time, c.duration, missing);
      const TickLog::Stamp in{s.time, s.tick, t.trial.index()};
      t.log.event(log::EventKind::TrialStart, in, c.text);
      // The trial stays open when its coupling is refused: its rows say what happened.
      ok = set_target(c, t, in);
      break;
    }
    case CommandKind::kSetCoupling:
      ok = set_target(c, t, at);
      break;
    case CommandKind::kEndTrial:
      if (c.trial != 0 && c.trial != t.trial.index()) break;  // the loop ended it at its time
      if (!t.trial.open()) return refuse(c, "no trial is running", t, at);
      t.log.coupling_change(t.coupling.target(), coupling::CouplingSettings{},
                            log::ParamSource::Protocol, at);
      t.coupling.set_validated_target(coupling::CouplingSettings{});
      t.trial.request_end();
      break;
    case CommandKind::kMark:
      t.log.event(log::make_event(c.event, s.time, s.tick, t.trial.index(), c.text));
      break;
    case CommandKind::kEnableTorque: {
      if (t.supervisor.latched_any() != 0)
        return refuse(c, "faults are latched: clear_faults first", t, at);
      if (t.session_end.active()) return refuse(c, "the session is aborting", t, at);
      std::array<bool, kExos> started{};
      t.torque.request_enable(s.time, started);
      for (int i = 0; i < kExos; ++i) effects.reset_wecc[i] = effects.reset_wecc[i] || started[i];
      t.log.event(log::EventKind::Info, at, "torque enable requested: drives to Operation Enabled");
      break;
    }
    case CommandKind::kDisableTorque:
      effects.disable_drives = {true, true};
      t.torque.disable();
      t.log.coupling_change(t.coupling.target(), coupling::CouplingSettings{},
                            log::ParamSource::Operator, at);
      t.coupling.set_validated_target(coupling::CouplingSettings{});
      t.log.event(log::EventKind::Info, at,
                  "torque disabled: drives to Switched On, coupling none");
      break;
    case CommandKind::kAbort:
      t.session_end.begin("abort command", false, t.torque, t.coupling, t.log, at);
      break;
    case CommandKind::kClearFaults:
      ok = clear_faults(c, s, t, effects, at);
      break;
  }
  if (ok) ++applied_;
  return ok;
}

bool CommandHandler::fault_condition_holds(const TickState& s, const CommandTargets& t, char* why,
                                           std::size_t n) {
  for (int i = 0; i < kExos; ++i) {
    const devices::X2Reading& r = s.reading[i];
    if (r.missing_fault) {
      std::snprintf(why, n, "exo %s: PDOs still missing", t.names[i]);
      return true;
    }
    if (r.bus_state == can::BusState::BusOff || r.imu_bus_state == can::BusState::BusOff) {
      std::snprintf(why, n, "exo %s: a channel is bus-off", t.names[i]);
      return true;
    }
  }
  if (t.log.writer() != nullptr && t.log.writer()->failed()) {
    std::snprintf(why, n, "the session log failed");
    return true;
  }
  const char* const names[kExos] = {t.names[0], t.names[1]};
  return t.supervisor.condition_holds(why, n, names);
}

}  // namespace exodyad::engine
