// Builds the KDL chains of the three supports from the planar parameters (the coordinate maps
// and their derivation are in chains.hpp), and the per-thread workspaces.
#include "model/chains.hpp"

#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>

#include "model/names.hpp"

namespace exodyad::model {

const char* to_string(Leg leg) { return kLegTexts[static_cast<std::size_t>(leg)]; }

const char* to_string(Support support) {
  switch (support) {
    case Support::LeftStance:
      return "left stance";
    case Support::RightStance:
      return "right stance";
    case Support::Hanging:
      return "hanging";
  }
  return "?";
}

const char* to_string(Contact contact) {
  const auto i = static_cast<std::size_t>(contact);
  return i < kContactTexts.size() ? kContactTexts[i] : "?";
}

const char* to_string(Body body) {
  switch (body) {
    case Body::Backpack:
      return "backpack";
    case Body::LeftThigh:
      return "left_thigh";
    case Body::LeftShank:
      return "left_shank";
    case Body::RightThigh:
      return "right_thigh";
    case Body::RightShank:
      return "right_shank";
  }
  return "?";
}

namespace {

// A body on a chain segment. `com_z` is the COM along the segment frame's z axis measured from
// the segment's tip frame (KDL expresses a segment's inertia in its tip frame); the normal
// offset is along x. Only iyy matters in the plane; ixx = izz = iyy keeps the 3-D body physical.
KDL::RigidBodyInertia planar_inertia(const SegmentInertia& s, double com_z) {
  const double i = s.inertia_com;
  return KDL::RigidBodyInertia(s.mass, KDL::Vector(s.com_normal, 0, com_z),
                               KDL::RotationalInertia(i, i, i, 0, 0, 0));
}

// One revolute segment: a RotY joint at the base frame's origin, the tip `tip_z` along the
// rotated frame's z axis.
KDL::Segment segment(const std::string& name, double tip_z, const KDL::RigidBodyInertia& body) {
  return KDL::Segment(name, KDL::Joint(name + "_joint", KDL::Joint::RotY),
                      KDL::Frame(KDL::Vector(0, 0, tip_z)), body);
}

}  // namespace

void build_chains(ExoModel::Impl& impl) {
  const PlanarParameters& p = impl.params;
  const double lt = p.thigh_length, ls = p.shank_length;
  const auto& bp = p.bodies[static_cast<int>(Body::Backpack)];
  for (int side = 0; side < 2; ++side) {
    const Leg stance_leg = side == 0 ? Leg::Left : Leg::Right;
    const int hip_st = side == 0 ? kHipL : kHipR, knee_st = side == 0 ? kKneeL : kKneeR;
    const int hip_sw = side == 0 ? kHipR : kHipL, knee_sw = side == 0 ? kKneeR : kKneeL;
    const auto& thigh_st =
        p.bodies[static_cast<int>(side == 0 ? Body::LeftThigh : Body::RightThigh)];
    const auto& shank_st =
        p.bodies[static_cast<int>(side == 0 ? Body::LeftShank : Body::RightShank)];
    const auto& thigh_sw =
        p.bodies[static_cast<int>(side == 0 ? Body::RightThigh : Body::LeftThigh)];
    const auto& shank_sw =
        p.bodies[static_cast<int>(side == 0 ? Body::RightShank : Body::LeftShank)];
    const std::string st = to_string(stance_leg), sw = side == 0 ? "right" : "left";

    // Stance: ankle (ground) -> knee -> hip -> hip (backpack) -> swing knee -> swing ankle. The
    // tip frames of the first three segments coincide with the URDF link frames (knee, hip,
    // hip); the swing leg's tip frames sit at the distal ends, so their COMs shift by the length.
    auto& s = impl.stance[side];
    s.chain = KDL::Chain();
    s.chain.addSegment(segment(st + "_shank", ls, planar_inertia(shank_st, -shank_st.com_along)));
    s.chain.addSegment(segment(st + "_thigh", lt, planar_inertia(thigh_st, -thigh_st.com_along)));
    s.chain.addSegment(segment("backpack", 0, planar_inertia(bp, bp.com_along)));
    s.chain.addSegment(
        segment(sw + "_thigh", -lt, planar_inertia(thigh_sw, lt - thigh_sw.com_along)));
    s.chain.addSegment(
        segment(sw + "_shank", -ls, planar_inertia(shank_sw, ls - shank_sw.com_along)));
    s.T.setZero();
    s.T(0, kPitch) = 1;  // stance shank's world angle: pitch - hip + knee
    s.T(0, hip_st) = -1;
    s.T(0, knee_st) = 1;
    s.T(1, knee_st) = -1;  // stance knee, traversed distal to proximal
    s.T(2, hip_st) = 1;    // stance hip, traversed distal to proximal
    s.T(3, hip_sw) = -1;
    s.T(4, knee_sw) = 1;

    // Hanging, this leg: hip axis (fixed) -> backpack pitch -> hip -> knee -> ankle. The backpack
    // body rides on the left chain only.
    const int hip = side == 0 ? kHipL : kHipR, knee = side == 0 ? kKneeL : kKneeR;
    const auto& thigh = thigh_st;
    const auto& shank = shank_st;
    auto& h = impl.hanging[side];
    h.chain = KDL::Chain();
    h.chain.addSegment(
        segment(st + "_base_pitch", 0,
                side == 0 ? planar_inertia(bp, bp.com_along) : KDL::RigidBodyInertia::Zero()));
    h.chain.addSegment(segment(st + "_thigh", -lt, planar_inertia(thigh, lt - thigh.com_along)));
    h.chain.addSegment(segment(st + "_shank", -ls, planar_inertia(shank, ls - shank.com_along)));
    h.T.setZero();
    h.T(0, kPitch) = 1;
    h.T(1, hip) = -1;
    h.T(2, knee) = 1;
  }
}

std::unique_ptr<const ExoModel> ExoModel::load(const std::filesystem::path& urdf,
                                               const ModelParameters& params) {
  auto impl = std::make_unique<Impl>();
  impl->urdf_path = urdf;
  impl->params = load_planar_parameters(urdf, params);
  for (const auto& b : impl->params.bodies) impl->total_mass += b.mass;
  build_chains(*impl);
  return std::unique_ptr<const ExoModel>(new ExoModel(std::move(impl)));
}

ExoModel::ExoModel(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ExoModel::~ExoModel() = default;

double ExoModel::thigh_length() const { return impl_->params.thigh_length; }
double ExoModel::shank_length() const { return impl_->params.shank_length; }
double ExoModel::backpack_height() const { return impl_->params.backpack_height; }
const Vec4& ExoModel::rotor_inertia() const { return impl_->params.rotor_inertia; }
const SegmentInertia& ExoModel::body(Body b) const {
  return impl_->params.bodies[static_cast<int>(b)];
}
double ExoModel::total_mass() const { return impl_->total_mass; }
const std::filesystem::path& ExoModel::urdf_path() const { return impl_->urdf_path; }

template <int N>
ChainWorkspace<N>::ChainWorkspace(const MappedChain<N>& m)
    : mapped(&m),
      dyn(m.chain, KDL::Vector(0, 0, -kGravity)),
      jac(m.chain),
      jacdot(m.chain),
      fk(m.chain),
      q(N),
      qd(N),
      tau(N),
      qv(N),
      H(N),
      J(N),
      frames(m.chain.getNrOfSegments()) {
  jacdot.setHybridRepresentation();  // base frame axes, reference point at the tip
}

template struct ChainWorkspace<5>;
template struct ChainWorkspace<3>;

ModelData::Workspace::Workspace(const ExoModel::Impl& impl)
    : stance{ChainWorkspace<5>(impl.stance[0]), ChainWorkspace<5>(impl.stance[1])},
      hanging{ChainWorkspace<3>(impl.hanging[0]), ChainWorkspace<3>(impl.hanging[1])} {}

ModelData::ModelData(const ExoModel& model)
    : model_(&model), ws_(std::make_unique<Workspace>(model.impl())) {}
ModelData::~ModelData() = default;
ModelData::ModelData(ModelData&&) noexcept = default;
ModelData& ModelData::operator=(ModelData&&) noexcept = default;

}  // namespace exodyad::model
