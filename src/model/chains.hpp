#pragma once
// Internal to src/model: the resolved planar parameters, the KDL chains of the three supports
// with their constant coordinate maps, and the per-thread KDL workspace.
//
// Every chain joint is a KDL RotY joint. A positive rotation about +y turns +x toward -z, i.e. it
// is CLOCKWISE in our (x forward, y up) plane. With phi_b = pitch, phi_thigh = pitch - hip and
// phi_shank = pitch - hip + knee the world RotY angles of the bodies, each chain joint angle is
// the difference of two consecutive bodies' angles, a constant linear map c = T q:
//   left stance  (root: left ankle on the ground; left shank, left thigh, backpack, right thigh,
//                 right shank; tip: right ankle):
//     c = [pitch - hip_L + knee_L, -knee_L, hip_L, -hip_R, knee_R]
//   right stance: the mirror, c = [pitch - hip_R + knee_R, -knee_R, hip_R, -hip_L, knee_L]
//   hanging (root: the hip axis, fixed), one chain per leg sharing the base pitch joint
//   (backpack, thigh, shank; the backpack's mass is in the left one only):
//     c = [pitch, -hip, knee]
// Because T is constant: M_q = T^T M_c T, (C qd)_q = T^T (C qd)_c with qd_c = T qd,
// g_q = T^T g_c, J_q = J_c T, Jdot_q qd = Jdot_c qd_c. The hanging dynamics is the sum of the
// two leg chains' (the Lagrangian is a sum over bodies).
#include <array>
#include <cassert>
#include <filesystem>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntarrayvel.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <limits>
#include <vector>

#include "model/model.hpp"

namespace exodyad::model {

// The planar mechanism after the URDF and the parameters were applied.
struct PlanarParameters {
  double thigh_length = 0;
  double shank_length = 0;
  double backpack_height = 0;
  std::array<SegmentInertia, 5> bodies{};  // indexed by Body, payloads included
  Vec4 rotor_inertia = Vec4::Zero();
};

// Reads and checks the URDF and the parameters (src/model/urdf_loader.cpp). Throws ModelError.
PlanarParameters load_planar_parameters(const std::filesystem::path& urdf,
                                        const ModelParameters& params);

// Combines two rigid bodies fixed to the same segment (parallel-axis theorem).
SegmentInertia combine(const SegmentInertia& a, const SegmentInertia& b);

template <int N>
struct MappedChain {
  KDL::Chain chain;
  Eigen::Matrix<double, N, 5> T;  // chain joint angles = T q
};

struct ExoModel::Impl {
  std::filesystem::path urdf_path;
  PlanarParameters params;
  double total_mass = 0;
  std::array<MappedChain<5>, 2> stance;   // [Leg::Left] = left stance, [Leg::Right] = right
  std::array<MappedChain<3>, 2> hanging;  // [Leg::Left] carries the backpack
};

// Builds the four chains from the planar parameters (src/model/chains.cpp).
void build_chains(ExoModel::Impl& impl);

// KDL solvers and arrays for one chain. The solvers keep references to the chain, which lives in
// the ExoModel (heap, never moved).
template <int N>
struct ChainWorkspace {
  explicit ChainWorkspace(const MappedChain<N>& mapped);
  const MappedChain<N>* mapped;
  KDL::ChainDynParam dyn;
  KDL::ChainJntToJacSolver jac;
  KDL::ChainJntToJacDotSolver jacdot;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::JntArray q, qd, tau;
  KDL::JntArrayVel qv;
  KDL::JntSpaceInertiaMatrix H;
  KDL::Jacobian J;
  KDL::Twist jdot_qd;
  std::vector<KDL::Frame> frames;  // tip frame of every segment, sized once
};

// A KDL solver fails only when a workspace does not fit its chain, and both are sized once, at
// construction: an internal error, loud in a debug build, a refusal (NaN outputs) in every build.
inline bool solved(int kdl_error) {
  assert(kdl_error == KDL::SolverI::E_NOERROR && "KDL solver failed on a workspace of its chain");
  return kdl_error == KDL::SolverI::E_NOERROR;
}

inline constexpr double kRefused = std::numeric_limits<double>::quiet_NaN();

struct ModelData::Workspace {
  explicit Workspace(const ExoModel::Impl& impl);
  std::array<ChainWorkspace<5>, 2> stance;
  std::array<ChainWorkspace<3>, 2> hanging;
  Dynamics left, right;  // for the blend
};

}  // namespace exodyad::model
