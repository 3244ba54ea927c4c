// M(q), C(q, qd) qd and g(q) in the 5 generalized coordinates, from KDL's ChainDynParam on the
// chain of the support (maps in chains.hpp). KDL's results are copied into fixed-size matrices
// before any product so that no Eigen temporary of dynamic size (a heap allocation) appears.
#include "model/chains.hpp"

namespace exodyad::model {
namespace {

bool refuse(Dynamics& out) {
  out.M.setConstant(kRefused);
  out.Cqd.setConstant(kRefused);
  out.g.setConstant(kRefused);
  return false;
}

// Adds the chain's contribution T^T (.)_c T to `out` (or assigns it when `assign`).
template <int N>
bool chain_dynamics(ChainWorkspace<N>& w, const Vec5& q, const Vec5& qd, bool assign,
                    Dynamics& out) {
  using MatN = Eigen::Matrix<double, N, N>;
  using VecN = Eigen::Matrix<double, N, 1>;
  const auto& T = w.mapped->T;
  w.q.data.noalias() = T * q;
  w.qd.data.noalias() = T * qd;
  // ChainDynParam: JntToMass gives H(q); JntToCoriolis runs RNE with qdd = 0 and no gravity,
  // i.e. C(q, qd) qd; JntToGravity gives the joint torques that hold the chain against gravity
  // (so that H qdd + C qd + g = tau).
  if (!solved(w.dyn.JntToMass(w.q, w.H))) return refuse(out);
  const MatN H = w.H.data;
  const Mat5 M = T.transpose() * H * T;
  if (!solved(w.dyn.JntToCoriolis(w.q, w.qd, w.tau))) return refuse(out);
  const Vec5 Cqd = T.transpose() * VecN(w.tau.data);
  if (!solved(w.dyn.JntToGravity(w.q, w.tau))) return refuse(out);
  const Vec5 g = T.transpose() * VecN(w.tau.data);
  if (assign) {
    out.M = M;
    out.Cqd = Cqd;
    out.g = g;
  } else {
    out.M += M;
    out.Cqd += Cqd;
    out.g += g;
  }
  return true;
}

}  // namespace

bool compute_dynamics(const ExoModel& model, ModelData& data, Support support, const Vec5& q,
                      const Vec5& qd, Dynamics& out) {
  if (!data.serves(model)) return refuse(out);
  auto& ws = data.workspace();
  switch (support) {
    case Support::LeftStance:
      return chain_dynamics(ws.stance[0], q, qd, true, out);
    case Support::RightStance:
      return chain_dynamics(ws.stance[1], q, qd, true, out);
    case Support::Hanging:
      return chain_dynamics(ws.hanging[0], q, qd, true, out) &&
             chain_dynamics(ws.hanging[1], q, qd, false, out);
  }
  return refuse(out);  // not a Support
}

bool compute_blended_dynamics(const ExoModel& model, ModelData& data, double alpha, const Vec5& q,
                              const Vec5& qd, Dynamics& out) {
  if (!data.serves(model)) return refuse(out);
  alpha = alpha > 0 ? (alpha < 1 ? alpha : 1) : 0;  // NaN -> 0
  auto& ws = data.workspace();
  if (alpha == 1) return compute_dynamics(model, data, Support::LeftStance, q, qd, out);
  if (alpha == 0) return compute_dynamics(model, data, Support::RightStance, q, qd, out);
  if (!compute_dynamics(model, data, Support::LeftStance, q, qd, ws.left) ||
      !compute_dynamics(model, data, Support::RightStance, q, qd, ws.right))
    return refuse(out);
  out.M = alpha * ws.left.M + (1 - alpha) * ws.right.M;
  out.Cqd = alpha * ws.left.Cqd + (1 - alpha) * ws.right.Cqd;
  out.g = alpha * ws.left.g + (1 - alpha) * ws.right.g;
  return true;
}

}  // namespace exodyad::model
