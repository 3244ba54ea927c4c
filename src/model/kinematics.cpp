// Ankle kinematics (position, 2x5 Jacobian, Jdot qd), joint positions for plots and the
// potential energy, from KDL's solvers on the chains of chains.hpp. Our planar (x, y) is the
// chains' (x, z); every chain's root frame is gravity-aligned.
#include "model/chains.hpp"

namespace exodyad::model {
namespace {

Vec2 planar(const KDL::Vector& v) { return Vec2(v.x(), v.z()); }

bool refuse(PointKinematics& out) {
  out.r.setConstant(kRefused);
  out.rd.setConstant(kRefused);
  out.J.setConstant(kRefused);
  out.Jdot_qd.setConstant(kRefused);
  return false;
}

bool refuse(JointPositions& out) {
  for (Vec2* p :
       {&out.hip, &out.knee_L, &out.knee_R, &out.ankle_L, &out.ankle_R, &out.backpack_top})
    p->setConstant(kRefused);
  return false;
}

template <int N>
void set_joints(ChainWorkspace<N>& w, const Vec5& q) {
  w.q.data.noalias() = w.mapped->T * q;
}

// The chain's tip (a swing ankle, or an ankle of a hanging leg) relative to its root.
template <int N>
bool tip_kinematics(ChainWorkspace<N>& w, const Vec5& q, const Vec5& qd, PointKinematics& out) {
  const auto& T = w.mapped->T;
  set_joints(w, q);
  w.qd.data.noalias() = T * qd;
  KDL::Frame tip;
  if (!solved(w.fk.JntToCart(w.q, tip))) return refuse(out);
  // Reference point: the tip; axes: the root's.
  if (!solved(w.jac.JntToJac(w.q, w.J))) return refuse(out);
  w.qv.q = w.q;
  w.qv.qdot = w.qd;
  // Hybrid: d/dt(J) qd, root axes, tip point.
  if (!solved(w.jacdot.JntToJacDot(w.qv, w.jdot_qd))) return refuse(out);
  out.r = planar(tip.p);
  Eigen::Matrix<double, 2, N> Jc;
  Jc.row(0) = w.J.data.row(0);
  Jc.row(1) = w.J.data.row(2);
  out.J.noalias() = Jc * T;
  out.rd.noalias() = out.J * qd;
  out.Jdot_qd = planar(w.jdot_qd.vel);
  return true;
}

template <int N>
Vec2 tip_position(ChainWorkspace<N>& w, const Vec5& q) {
  set_joints(w, q);
  KDL::Frame tip;
  if (!solved(w.fk.JntToCart(w.q, tip))) return Vec2::Constant(kRefused);
  return planar(tip.p);
}

template <int N>
bool frames(ChainWorkspace<N>& w, const Vec5& q) {
  set_joints(w, q);
  return solved(w.fk.JntToCart(w.q, w.frames));
}

template <int N>
double chain_potential(const ChainWorkspace<N>& w) {
  double v = 0;
  for (unsigned i = 0; i < w.mapped->chain.getNrOfSegments(); ++i) {
    const auto& inertia = w.mapped->chain.getSegment(i).getInertia();
    v += inertia.getMass() * kGravity * (w.frames[i] * inertia.getCOG()).z();
  }
  return v;
}

}  // namespace

bool swing_ankle(const ExoModel& model, ModelData& data, Support stance, const Vec5& q,
                 const Vec5& qd, PointKinematics& out) {
  if (!data.serves(model) || stance == Support::Hanging) return refuse(out);
  return tip_kinematics(data.workspace().stance[stance == Support::LeftStance ? 0 : 1], q, qd, out);
}

bool ankle_from_hip(const ExoModel& model, ModelData& data, Leg leg, const Vec5& q, const Vec5& qd,
                    PointKinematics& out) {
  if (!data.serves(model)) return refuse(out);
  return tip_kinematics(data.workspace().hanging[leg == Leg::Left ? 0 : 1], q, qd, out);
}

Vec2 swing_ankle_position(const ExoModel& model, ModelData& data, Support stance, const Vec5& q) {
  if (!data.serves(model) || stance == Support::Hanging) return Vec2::Constant(kRefused);
  return tip_position(data.workspace().stance[stance == Support::LeftStance ? 0 : 1], q);
}

Vec2 ankle_position_from_hip(const ExoModel& model, ModelData& data, Leg leg, const Vec5& q) {
  if (!data.serves(model)) return Vec2::Constant(kRefused);
  return tip_position(data.workspace().hanging[leg == Leg::Left ? 0 : 1], q);
}

bool joint_positions(const ExoModel& model, ModelData& data, Support support, const Vec5& q,
                     JointPositions& out) {
  if (!data.serves(model)) return refuse(out);
  const KDL::Vector top(0, 0, model.backpack_height());
  auto& ws = data.workspace();
  if (support == Support::Hanging) {
    auto& l = ws.hanging[0];
    auto& r = ws.hanging[1];
    if (!frames(l, q) || !frames(r, q)) return refuse(out);
    out.hip = Vec2::Zero();
    out.knee_L = planar(l.frames[1].p);
    out.ankle_L = planar(l.frames[2].p);
    out.knee_R = planar(r.frames[1].p);
    out.ankle_R = planar(r.frames[2].p);
    out.backpack_top = planar(l.frames[0] * top);
    return true;
  }
  const bool left = support == Support::LeftStance;
  auto& w = ws.stance[left ? 0 : 1];
  if (!frames(w, q)) return refuse(out);
  // Tip frames: stance knee, hip (thigh), hip (backpack), swing knee, swing ankle.
  out.hip = planar(w.frames[2].p);
  out.backpack_top = planar(w.frames[2] * top);
  (left ? out.ankle_L : out.ankle_R) = Vec2::Zero();
  (left ? out.knee_L : out.knee_R) = planar(w.frames[0].p);
  (left ? out.knee_R : out.knee_L) = planar(w.frames[3].p);
  (left ? out.ankle_R : out.ankle_L) = planar(w.frames[4].p);
  return true;
}

double potential_energy(const ExoModel& model, ModelData& data, Support support, const Vec5& q) {
  if (!data.serves(model)) return kRefused;
  auto& ws = data.workspace();
  if (support == Support::Hanging) {
    if (!frames(ws.hanging[0], q) || !frames(ws.hanging[1], q)) return kRefused;
    return chain_potential(ws.hanging[0]) + chain_potential(ws.hanging[1]);
  }
  auto& w = ws.stance[support == Support::LeftStance ? 0 : 1];
  if (!frames(w, q)) return kRefused;
  return chain_potential(w);
}

}  // namespace exodyad::model
