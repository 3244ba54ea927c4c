#pragma once
// A plant for closed-loop tests of the estimator and WECC: the exo model itself integrated
// forward (semi-implicit Euler, 0.5 ms substeps, the command held over the tick), with the
// rotor inertia and a smooth Coulomb + viscous friction on the drive side, a "user" who drives a
// reference with a PD controller, and noisy sensors (encoders, drive velocity, strain gauges,
// IMU, foot forces).
//
// The user either has no body (a PD acting directly on the exo: the estimator's tests) or wears
// the exo with a body (worn_model: the exo with the user's segments added as payloads,
// user_body_parameters()), whose own weight and inertia along the reference he carries himself
// (inverse dynamics of his body as a feed-forward, plus the PD). With a body, the true
// interaction torque is what the exo's links receive from the user,
// M_exo qdd + C_exo qd + g_exo - S' tau_link, as the simulator defines it. A controller that
// compensates the exo's inertia is only stable with the wearer's inertia in the loop (the
// derivation in control/wecc.hpp), so WECC's closed-loop tests use a body.

#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>
#include <random>

#include "control/exo_state.hpp"
#include "model/model.hpp"

namespace exodyad::control::testing {

inline std::filesystem::path x2_urdf() {
  return std::filesystem::path(EXODYAD_SOURCE_DIR) / "hw" / "x2.urdf";
}

// CORC's friction and rotor inertia (docs/hardware.md).
inline const Vec4 kRotorInertia = Vec4::Constant(1.9);
inline const Vec4 kViscous(5.01, 3.26, 4.30, 4.45);
inline const Vec4 kCoulomb(4.58, 4.67, 3.25, 5.16);

// Winter's normal-speed sagittal angles (Winter 2009), as a Fourier series (harmonics 0..3 of the
// 10-point DFT of the table at 0, 10, ..., 90 %): smooth, periodic, with exact derivatives.
class GaitReference {
 public:
  GaitReference() {
    const double hip[10] = {30, 27, 18, 8, 0, -8, -2, 15, 28, 32};
    const double knee[10] = {3, 15, 16, 9, 5, 10, 38, 60, 48, 18};
    fit(hip, hip_);
    fit(knee, knee_);
  }
  // Angle, rate, acceleration of hip (0) or knee (1) at gait phase p (cycles) for stride T (s).
  void evaluate(int joint, double p, double stride, double& q, double& qd, double& qdd) const {
    const double(&c)[4][2] = joint == 0 ? hip_ : knee_;
    const double w = 2 * std::numbers::pi / stride;
    q = c[0][0];
    qd = qdd = 0.0;
    for (int k = 1; k < 4; ++k) {
      const double a = 2 * std::numbers::pi * k * p;
      q += c[k][0] * std::cos(a) + c[k][1] * std::sin(a);
      qd += k * w * (-c[k][0] * std::sin(a) + c[k][1] * std::cos(a));
      qdd += -k * k * w * w * (c[k][0] * std::cos(a) + c[k][1] * std::sin(a));
    }
    const double deg = std::numbers::pi / 180.0;
    q *= deg;
    qd *= deg;
    qdd *= deg;
  }

 private:
  static void fit(const double (&v)[10], double (&c)[4][2]) {
    for (int k = 0; k < 4; ++k) {
      double a = 0, b = 0;
      for (int n = 0; n < 10; ++n) {
        a += v[n] * std::cos(2 * std::numbers::pi * k * n / 10.0);
        b += v[n] * std::sin(2 * std::numbers::pi * k * n / 10.0);
      }
      c[k][0] = (k == 0 ? 1.0 : 2.0) * a / 10.0;
      c[k][1] = (k == 0 ? 0.0 : 2.0) * b / 10.0;
    }
  }
  double hip_[4][2], knee_[4][2];
};

// A 75 kg user's segments on the X2's links, from Winter's anthropometrics (Table 4.1): thigh
// 0.100 M with its COM at 0.433 L and radius of gyration 0.323 L; shank and foot 0.0465 M +
// 0.0145 M, lumped at 0.433 L with 0.302 L; the rest (head, arms, trunk, 0.678 M) on the
// backpack, its COM 0.30 m above the hip with a radius of gyration of 0.20 m (an assumption of
// this test: about a third of a trunk's height).
inline model::ModelParameters user_body_parameters(double thigh_length = 0.39,
                                                   double shank_length = 0.40, double mass = 75.0) {
  model::ModelParameters p;
  p.rotor_inertia = kRotorInertia;
  const double thigh = 0.100 * mass, shank = (0.0465 + 0.0145) * mass, trunk = 0.678 * mass;
  p.thigh_payload = {thigh, 0.433 * thigh_length, 0.0, thigh * std::pow(0.323 * thigh_length, 2)};
  p.shank_payload = {shank, 0.433 * shank_length, 0.0, shank * std::pow(0.302 * shank_length, 2)};
  p.backpack_payload = {trunk, 0.30, 0.0, trunk * 0.20 * 0.20};
  return p;
}

struct UserGains {  // joint impedance of the simulated user (van der Kooij 2022: hip swing 34..66)
  Vec5 stiffness = (Vec5() << 400.0, 60.0, 40.0, 60.0, 40.0).finished();  // Nm/rad
  Vec5 damping = (Vec5() << 40.0, 4.0, 3.0, 4.0, 3.0).finished();         // Nm s/rad
};

// Standard deviations of the sensors (times Plant::noise_scale).
struct SensorNoise {
  double position = 1e-4;  // rad (encoder: a pessimistic 16 counts)
  double velocity = 0.02;  // rad/s (drive velocity)
  double strain = 0.3;     // Nm
  double pitch = 1e-3;     // rad (IMU orientation)
  double gyro = 0.01;      // rad/s
  double foot = 5.0;       // sensor units
};

class Plant {
 public:
  Plant(const model::ExoModel& model, std::uint64_t seed)
      : model_(model), data_(model), rng_(seed) {}
  // A user with a body: `worn` is the exo with the user's segments (both must outlive the plant).
  Plant(const model::ExoModel& exo, const model::ExoModel& worn, std::uint64_t seed)
      : model_(exo), data_(exo), rng_(seed), worn_(&worn), worn_data_(worn) {}

  Vec5 q = Vec5::Zero(), qd = Vec5::Zero();
  Vec5 tau_user = Vec5::Zero();  // the true interaction torque of the last substep
  Vec4 tau_link = Vec4::Zero();  // the true strain-gauge torque of the last substep
  Vec5 qdd = Vec5::Zero();       // the true acceleration of the last substep
  double alpha = 0.5;            // stance blend of the plant (1 left, 0 right)
  bool hanging = false;
  double foot_force[2] = {0.0, 0.0};
  double noise_scale = 1.0;
  SensorNoise sensor_noise;
  Vec5 qdd_ref = Vec5::Zero();  // the reference's acceleration (the body's feed-forward)

  // One control tick of length dt with the motor command held; the user's PD toward the
  // reference (q_ref, qd_ref) plus a feed-forward user torque.
  void advance(const Vec4& tau_motor, const Vec5& q_ref, const Vec5& qd_ref, const UserGains& user,
               const Vec5& user_feedforward, double dt) {
    const int substeps = 6;
    const double h = dt / substeps;
    model::Dynamics dyn;
    model::Dynamics exo_dyn;
    for (int k = 0; k < substeps; ++k) {
      dynamics(model_, data_, dyn);
      tau_user = user.stiffness.cwiseProduct(q_ref - q) + user.damping.cwiseProduct(qd_ref - qd) +
                 user_feedforward;
      if (worn_) {
        // The user's muscles: PD + his own body's inverse dynamics along the reference; the plant
        // integrates exo + body.
        exo_dyn = dyn;
        dynamics(*worn_, *worn_data_, dyn);
        tau_user += (dyn.M - exo_dyn.M) * qdd_ref + (dyn.Cqd - exo_dyn.Cqd) + (dyn.g - exo_dyn.g);
      }
      Vec4 friction;
      for (int j = 0; j < 4; ++j) {
        friction[j] = kCoulomb[j] * std::tanh(qd[1 + j] / 0.005) + kViscous[j] * qd[1 + j];
      }
      model::Mat5 mb = dyn.M;
      mb.diagonal().tail<4>() += kRotorInertia;
      Vec5 force = tau_user - dyn.Cqd - dyn.g;
      force.tail<4>() += tau_motor - friction;
      qdd = mb.ldlt().solve(force);
      // Drive side: J_r qdd = tau_motor - friction - tau_link.
      tau_link = tau_motor - friction - kRotorInertia.cwiseProduct(qdd.tail<4>());
      if (worn_) {  // what the exo's links receive from the user
        tau_user = exo_dyn.M * qdd + exo_dyn.Cqd + exo_dyn.g;
        tau_user.tail<4>() -= tau_link;
      }
      qd += h * qdd;
      q += h * qd;
    }
  }

  ExoMeasurement measure() {
    // A unit normal, scaled: noise_scale may be 0 (no noise), which is no standard deviation
    // std::normal_distribution accepts.
    std::normal_distribution<double> unit;
    const auto n = [&](std::mt19937_64& rng) { return noise_scale * unit(rng); };
    ExoMeasurement m;
    const SensorNoise& sn = sensor_noise;
    for (int j = 0; j < 4; ++j) {
      m.q_joint[j] = q[1 + j] + sn.position * n(rng_);
      m.qd_joint[j] = qd[1 + j] + sn.velocity * n(rng_);
      m.tau_strain[j] = tau_link[j] + sn.strain * n(rng_);
    }
    const double pitch = q[0] + sn.pitch * n(rng_);
    m.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()));
    m.imu_gyro = Eigen::Vector3d(0.0, qd[0] + sn.gyro * n(rng_), 0.0);
    m.foot_force[0] = foot_force[0] + sn.foot * n(rng_);
    m.foot_force[1] = foot_force[1] + sn.foot * n(rng_);
    return m;
  }

 private:
  void dynamics(const model::ExoModel& m, model::ModelData& d, model::Dynamics& out) const {
    if (hanging) {
      model::compute_dynamics(m, d, model::Support::Hanging, q, qd, out);
    } else {
      model::compute_blended_dynamics(m, d, alpha, q, qd, out);
    }
  }

  const model::ExoModel& model_;
  model::ModelData data_;
  std::mt19937_64 rng_;
  const model::ExoModel* worn_ = nullptr;
  std::optional<model::ModelData> worn_data_;
};

}  // namespace exodyad::control::testing
