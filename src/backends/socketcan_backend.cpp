#include "backends/socketcan_backend.hpp"

#include <array>
#include <exception>
#include <string>

#include "backends/interface_names.hpp"
#include "can/socketcan_bus.hpp"

namespace exodyad::backends {

using engine::kExos;

namespace {

class SocketCanBackend final : public engine::BusBackend {
 public:
  explicit SocketCanBackend(const engine::DyadConfig& dyad) {
    for (int i = 0; i < kExos; ++i) {
      hw_[i] = dyad.exo[i].hw;
      bitrate_[i] = dyad.exo[i].bitrate;
    }
  }

  std::string open(const engine::EngineClock& /*clock*/) override {
    for (int i = 0; i < kExos; ++i) {
      const devices::X2Config& hw = hw_[i];
      const bool imu_channel = hw.imu.present && hw.imu.separate_channel;
      const std::string* names[] = {&hw.can_interface, &hw.imu_interface};
      for (int c = 0; c < (imu_channel ? 2 : 1); ++c) {
        const std::string key = c == 0 ? "can_interface" : "imu_interface";
        auto& slot = (c == 0 ? main_ : imu_)[i];
        try {
          slot = can::SocketCanBus::open(*names[c]);
        } catch (const std::exception& e) {
          return "exo " + hw.name + ": " + key + " '" + *names[c] + "': " + e.what();
        }
        // Before anything is sent: a controller at another bit rate than the nodes' would only
        // produce error frames (or, worse, the other exo's channel is plugged in).
        if (const std::string m =
                can::bit_rate_mismatch(*names[c], slot->controller_info(), bitrate_[i]);
            !m.empty())
          return "exo " + hw.name + ": " + key + " '" + *names[c] + "': " + m;
      }
    }
    return {};
  }
  std::string describe() const override { return "SocketCAN"; }
  can::Bus& main(int exo) override { return *main_[exo]; }
  can::Bus* imu(int exo) override { return imu_[exo].get(); }
  bool lockstep() const override { return false; }

 private:
  std::array<devices::X2Config, kExos> hw_;
  std::array<std::uint32_t, kExos> bitrate_{};
  std::array<std::unique_ptr<can::SocketCanBus>, kExos> main_, imu_;
};

}  // namespace

void validate_real_exos(const engine::DyadConfig& dyad) {
  check_interface_names(dyad, false);
  dyad.validate_for_real_exos();
}

std::unique_ptr<engine::BusBackend> make_socketcan_backend(const engine::DyadConfig& dyad) {
  validate_real_exos(dyad);
  return std::make_unique<SocketCanBackend>(dyad);
}

}  // namespace exodyad::backends
