#pragma once
// Where the engine's buses come from. Hardware and simulator are interchangeable below the CAN
// bus (docs/architecture.md, One process, two exoskeletons): the engine only sees can::Bus
// objects. Whoever creates the engine chooses its backend and hands it over (Engine::create);
// the backends themselves (the built-in simulated dyad, SocketCAN interfaces) live in
// src/backends, above the engine, so the engine knows nothing of the simulator.
#include <string>

#include "can/bus.hpp"
#include "engine/clock.hpp"

namespace exodyad::engine {

class BusBackend {
 public:
  virtual ~BusBackend() = default;
  // Brings the buses up, once, at start-up: after the bus load was checked, before any node is
  // configured. `clock` is the engine's, for the nodes behind the buses that need one (the
  // simulated dyad runs on it); it outlives the backend's use of it. Returns "" or why the
  // buses are not there ("exo A: can_interface 'can0': ...: No such device"); never throws.
  virtual std::string open(const EngineClock& clock) = 0;
  virtual std::string describe() const = 0;  // "simulated dyad (lockstep, seed 1)"
  // An exo's channels, after open(). imu(): nullptr when the IMU shares main (or there is none).
  virtual can::Bus& main(int exo) = 0;
  virtual can::Bus* imu(int exo) = 0;
  // Whether every node answers a SYNC before its send returns (the simulated dyad in lockstep):
  // only such a backend can be driven by the stepped clock, which never waits for a PDO.
  virtual bool lockstep() const = 0;
  // Start-up is done (the simulated users may start walking).
  virtual void started_up() {}
};

}  // namespace exodyad::engine
