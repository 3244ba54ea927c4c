#pragma once
// An independent planar Lagrangian model of the X2, written for the tests only: no KDL, no URDF.
// Every point is a sum of body-fixed vectors rotated counter-clockwise (x forward, y up) by the
// body's angle, and every body angle is linear in q:
//   backpack  beta = -pitch,  thigh beta = hip - pitch,  shank beta = hip - pitch - knee
// (absolute thigh = hip - pitch, shank = hip - pitch - knee, measured from the
// downward vertical with the distal end forward, i.e. counter-clockwise; pitch forward lean is
// clockwise). Then, for p(q) = sum_k R(w_k q) v_k:
//   dp/dq = sum_k R(w_k q) P v_k w_k^T     (P = rotation by +90 deg)
//   Jdot qd = -sum_k (w_k qd)^2 R(w_k q) v_k
// and M = sum m J_c^T J_c + I w w^T, C qd = sum m J_c^T (Jdot_c qd), g = sum m g0 (dy_c/dq)^T.
#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "model/model.hpp"

namespace exodyad::model::reference {

struct Term {
  Vec5 w;  // body angle = w . q
  Vec2 v;  // body-fixed vector (at angle 0)
};

inline Vec2 rotate(double a, const Vec2& v) {
  return Vec2(std::cos(a) * v.x() - std::sin(a) * v.y(), std::sin(a) * v.x() + std::cos(a) * v.y());
}

struct Point {
  std::vector<Term> terms;

  Point plus(const Vec5& w, const Vec2& v) const {
    Point p = *this;
    p.terms.push_back({w, v});
    return p;
  }
  Vec2 position(const Vec5& q) const {
    Vec2 r = Vec2::Zero();
    for (const auto& t : terms) r += rotate(t.w.dot(q), t.v);
    return r;
  }
  Mat25 jacobian(const Vec5& q) const {
    Mat25 J = Mat25::Zero();
    for (const auto& t : terms) J += rotate(t.w.dot(q), Vec2(-t.v.y(), t.v.x())) * t.w.transpose();
    return J;
  }
  Vec2 jdot_qd(const Vec5& q, const Vec5& qd) const {
    Vec2 a = Vec2::Zero();
    for (const auto& t : terms) a -= std::pow(t.w.dot(qd), 2) * rotate(t.w.dot(q), t.v);
    return a;
  }
};

struct Body {
  double mass, inertia;  // kg, kg m^2 about the COM
  Vec5 w;                // angle
  Point com;
};

// The parameters as the tests type them in (CORC's numbers, not read from the model).
struct Params {
  double thigh_length = 0.39, shank_length = 0.40;
  SegmentInertia backpack{10.3, 0.25, -0.10, 0.2};
  SegmentInertia thigh{2.84, 0.272, 0.0, 0.0419};
  SegmentInertia shank{2.36, 0.352, 0.0, 0.0745};
};

struct Mechanism {
  std::vector<Body> bodies;
  Point ankle_L, ankle_R, knee_L, knee_R, hip;

  Mat5 M(const Vec5& q) const {
    Mat5 m = Mat5::Zero();
    for (const auto& b : bodies) {
      const Mat25 J = b.com.jacobian(q);
      m += b.mass * J.transpose() * J + b.inertia * b.w * b.w.transpose();
    }
    return m;
  }
  Vec5 Cqd(const Vec5& q, const Vec5& qd) const {
    Vec5 c = Vec5::Zero();
    for (const auto& b : bodies) c += b.mass * b.com.jacobian(q).transpose() * b.com.jdot_qd(q, qd);
    return c;
  }
  Vec5 g(const Vec5& q) const {
    Vec5 g = Vec5::Zero();
    for (const auto& b : bodies) g += b.mass * 9.81 * b.com.jacobian(q).row(1).transpose();
    return g;
  }
  double V(const Vec5& q) const {
    double v = 0;
    for (const auto& b : bodies) v += b.mass * 9.81 * b.com.position(q).y();
    return v;
  }
};

inline Vec5 unit(int i) { return Vec5::Unit(i); }

inline Mechanism make(Support support, const Params& p = {}) {
  const Vec5 w_b = -unit(kPitch);
  const Vec5 w_tl = unit(kHipL) - unit(kPitch), w_sl = w_tl - unit(kKneeL);
  const Vec5 w_tr = unit(kHipR) - unit(kPitch), w_sr = w_tr - unit(kKneeR);
  const double lt = p.thigh_length, ls = p.shank_length;
  const Vec2 thigh_com(p.thigh.com_normal, -p.thigh.com_along);
  const Vec2 shank_com(p.shank.com_normal, -p.shank.com_along);
  Mechanism m;
  if (support == Support::Hanging) {
    m.hip = Point{};
    m.knee_L = m.hip.plus(w_tl, Vec2(0, -lt));
    m.knee_R = m.hip.plus(w_tr, Vec2(0, -lt));
    m.ankle_L = m.knee_L.plus(w_sl, Vec2(0, -ls));
    m.ankle_R = m.knee_R.plus(w_sr, Vec2(0, -ls));
  } else if (support == Support::LeftStance) {
    m.ankle_L = Point{};
    m.knee_L = m.ankle_L.plus(w_sl, Vec2(0, ls));
    m.hip = m.knee_L.plus(w_tl, Vec2(0, lt));
    m.knee_R = m.hip.plus(w_tr, Vec2(0, -lt));
    m.ankle_R = m.knee_R.plus(w_sr, Vec2(0, -ls));
  } else {
    m.ankle_R = Point{};
    m.knee_R = m.ankle_R.plus(w_sr, Vec2(0, ls));
    m.hip = m.knee_R.plus(w_tr, Vec2(0, lt));
    m.knee_L = m.hip.plus(w_tl, Vec2(0, -lt));
    m.ankle_L = m.knee_L.plus(w_sl, Vec2(0, -ls));
  }
  m.bodies = {
      {p.backpack.mass, p.backpack.inertia_com, w_b,
       m.hip.plus(w_b, Vec2(p.backpack.com_normal, p.backpack.com_along))},
      {p.thigh.mass, p.thigh.inertia_com, w_tl, m.hip.plus(w_tl, thigh_com)},
      {p.shank.mass, p.shank.inertia_com, w_sl, m.knee_L.plus(w_sl, shank_com)},
      {p.thigh.mass, p.thigh.inertia_com, w_tr, m.hip.plus(w_tr, thigh_com)},
      {p.shank.mass, p.shank.inertia_com, w_sr, m.knee_R.plus(w_sr, shank_com)},
  };
  return m;
}

}  // namespace exodyad::model::reference
