#include "sim/sim_dyad.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sim/rng.hpp"

namespace exodyad::sim {

namespace {
using Clock = can::Clock;

// (GCC 12 warns falsely about "literal" + std::string chains; append instead.)
[[noreturn]] void bad_channels(const std::string& exo, const char* what) {
  std::string m = "sim dyad: exo ";
  m += exo;
  m += ": ";
  m += what;
  throw std::invalid_argument(m);
}

void check_channels(const SimDyadConfig& c, int i, bool main, bool imu) {
  if (!main) bad_channels(c.hw[i].name, "no main bus");
  if (c.hw[i].imu.present && c.hw[i].imu.separate_channel && !imu)
    bad_channels(c.hw[i].name, "imu.separate_channel is set but no IMU bus was given");
}
}  // namespace

class SimDyad::WallClock final : public canopen::TimeSource {
 public:
  canopen::Time now() const override { return Clock::now(); }
};

SimDyadConfig SimDyadConfig::defaults(const std::filesystem::path& urdf) {
  SimDyadConfig c;
  c.hw[0].name = std::string(1, 'A');  // (not = "A": a GCC 12 -Wrestrict false positive)
  c.hw[1].name = std::string(1, 'B');
  c.users = {paper_user_a(), paper_user_b()};
  for (auto& p : c.plant) p.urdf = urdf;
  return c;
}

void SimDyadConfig::validate() const {
  if (!(std::isfinite(control_period) && control_period > 0 && control_period <= 0.1))
    throw std::invalid_argument("sim dyad: control_period must be in (0, 0.1] s (got " +
                                std::to_string(control_period) + ")");
  for (int i = 0; i < 2; ++i) {
    hw[i].validate();
    plant[i].validate();
    users[i].validate();
  }
  if (hw[0].name == hw[1].name) {
    std::string m = "sim dyad: hw: both exos are named '";
    m += hw[0].name;
    throw std::invalid_argument(m + "'");
  }
}

SimDyad::SimDyad(const SimDyadConfig& config, const canopen::TimeSource* clock)
    : config_(config), wall_clock_(std::make_unique<WallClock>()) {
  clock_ = clock ? clock : wall_clock_.get();
  config_.validate();
}

SimDyad::~SimDyad() { stop(); }

void SimDyad::build() {
  std::uint64_t sm = config_.seed;
  for (int i = 0; i < 2; ++i) {
    SimulatedExoConfig p = config_.plant[i];
    p.control_period = config_.control_period;
    p.seed = splitmix64(sm);
    match_sensors_to(config_.hw[i], p.sensors);
    exos_[i] = std::make_unique<SimulatedExo>(p, config_.users[i]);
    for (int b = 0; b < 4; ++b)
      if (exos_[i]->sensor_model().button(static_cast<Button>(b)))
        buttons_[i] = static_cast<std::uint8_t>(buttons_[i] | 1u << b);
  }
  const NodesMode mode = rt_[0].main ? NodesMode::RealTime : NodesMode::Lockstep;
  for (int i = 0; i < 2; ++i)
    nodes_[i] = std::make_unique<X2Nodes>(config_.hw[i], *exos_[i], *clock_, mode, splitmix64(sm),
                                          config_.firmware[i]);
}

std::unique_ptr<SimDyad> SimDyad::lockstep(const SimDyadConfig& config,
                                           const std::array<LockstepChannels, 2>& channels,
                                           const canopen::TimeSource& clock) {
  std::unique_ptr<SimDyad> d(new SimDyad(config, &clock));
  for (int i = 0; i < 2; ++i)
    check_channels(d->config_, i, channels[i].main != nullptr, channels[i].imu != nullptr);
  d->build();
  for (int i = 0; i < 2; ++i) {
    X2Nodes& n = *d->nodes_[i];
    d->main_ep_[i] = channels[i].main->attach(n);
    can::Bus* imu = nullptr;
    if (d->config_.hw[i].imu.separate_channel && channels[i].imu) {
      d->imu_ep_[i] = channels[i].imu->attach(n.imu());
      imu = d->imu_ep_[i].get();
    }
    n.connect(*d->main_ep_[i], imu);
  }
  for (auto& n : d->nodes_) n->power_on(clock.now());
  return d;
}

std::unique_ptr<SimDyad> SimDyad::real_time(const SimDyadConfig& config,
                                            const std::array<RealTimeChannels, 2>& channels) {
  std::unique_ptr<SimDyad> d(new SimDyad(config, nullptr));
  for (int i = 0; i < 2; ++i)
    check_channels(d->config_, i, channels[i].main != nullptr, channels[i].imu != nullptr);
  d->rt_ = channels;
  d->build();
  for (int i = 0; i < 2; ++i)
    d->nodes_[i]->connect(*channels[i].main,
                          d->config_.hw[i].imu.separate_channel ? channels[i].imu : nullptr);
  return d;
}

void SimDyad::poll() {
  for (auto& n : nodes_) n->tick(clock_->now());
}

void SimDyad::inject_bus_state(int exo, devices::Channel channel, can::BusState state) {
  auto& ep = channel == devices::Channel::Main ? main_ep_.at(exo) : imu_ep_.at(exo);
  if (!ep) throw std::invalid_argument("sim dyad: no lockstep endpoint on that channel");
  ep->inject_state(state);
}

// ---------------------------------------------------------------- real time

void SimDyad::start() {
  if (running_) return;
  if (!rt_[0].main) throw std::logic_error("sim dyad: start() is for the real-time mode");
  stop_ = false;
  for (int i = 0; i < 2; ++i)
    waiting_for_torque_[i] = config_.walk_once_torque_on && !config_.plant[i].walking;
  for (auto& n : nodes_) n->power_on(Clock::now());
  for (int i = 0; i < 2; ++i) {
    threads_.emplace_back([this, i] { run_main(i); });
    if (config_.hw[i].imu.present && config_.hw[i].imu.separate_channel)
      threads_.emplace_back([this, i] { run_imu(i); });
  }
  running_ = true;
}

void SimDyad::stop() {
  stop_ = true;
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  running_ = false;
}

namespace {
bool torque_on(const X2Nodes& nodes) {
  for (int j = 0; j < devices::kJoints; ++j)
    if (nodes.drive_state(j) != canopen::Cia402State::OperationEnabled) return false;
  return true;
}
}  // namespace

void SimDyad::set_button(int exo, Button button, bool pressed) {
  const auto bit = static_cast<std::uint8_t>(1u << static_cast<int>(button));
  std::uint8_t& b = buttons_.at(exo);
  b = static_cast<std::uint8_t>(pressed ? b | bit : b & ~bit);
  if (running_)
    buttons_mailbox_[exo].store(kButtonsPending | b, std::memory_order_release);
  else
    exos_[exo]->set_button(button, pressed);
}

void SimDyad::run_main(int i) {
  X2Nodes& nodes = *nodes_[i];
  can::Bus& bus = *rt_[i].main;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(config_.control_period));
  auto next = Clock::now() + period;
  can::Frame f;
  while (!stop_.load(std::memory_order_relaxed)) {
    // Frames until the period ends (a flood cannot starve the plant).
    for (;;) {
      const can::ReceiveStatus st = bus.receive(f, next);
      if (st == can::ReceiveStatus::Frame) {
        nodes.handle(f, Clock::now());
        if (Clock::now() >= next) break;
        continue;
      }
      if (st == can::ReceiveStatus::Down) std::this_thread::sleep_until(next);
      break;
    }
    if (const std::uint8_t b = buttons_mailbox_[i].exchange(0, std::memory_order_acquire))
      for (int k = 0; k < 4; ++k) exos_[i]->set_button(static_cast<Button>(k), (b >> k & 1u) != 0);
    const auto now = Clock::now();
    int steps = 0;
    while (next <= now && steps < kMaxCatchUp) {
      nodes.advance(next);
      next += period;
      ++steps;
    }
    if (waiting_for_torque_[i] && torque_on(nodes)) {
      exos_[i]->walker().set_walking(true);
      waiting_for_torque_[i] = false;
    }
    if (next <= now) {  // too far behind: skip to now rather than burst
      const auto behind = (now - next) / period + 1;
      overruns_ += static_cast<std::uint64_t>(behind);
      next += behind * period;
    }
  }
}

void SimDyad::run_imu(int i) {
  ImuResponder& imu = nodes_[i]->imu();
  can::Bus& bus = *rt_[i].imu;
  can::Frame f;
  while (!stop_.load(std::memory_order_relaxed)) {
    // Short slices so that stop() is prompt.
    const can::ReceiveStatus st = bus.receive(f, Clock::now() + std::chrono::milliseconds(20));
    if (st == can::ReceiveStatus::Frame)
      imu.handle(f);
    else if (st == can::ReceiveStatus::Down)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace exodyad::sim
