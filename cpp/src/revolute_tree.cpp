#include "flexjoint/revolute_tree.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace flexjoint {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// A rotation whose third column is the unit vector k (the identity when k is +z), so
// that a rotation about k equals P Rz(q) P^T.
Mat3 frame_with_z(const Vec3& k) {
  if ((k - Vec3::UnitZ()).norm() < 1e-15) return Mat3::Identity();
  const Vec3 e = std::abs(k.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 x = (e - e.dot(k) * k).normalized();
  Mat3 P;
  P.col(0) = x;
  P.col(1) = k.cross(x);
  P.col(2) = k;
  return P;
}

Mat3 skew(const Vec3& c) {
  Mat3 S;
  S << 0.0, -c.z(), c.y(), c.z(), 0.0, -c.x(), -c.y(), c.x(), 0.0;
  return S;
}

// Spatial inertia of a rigid body (mass m, COM c, rotational inertia Ic about the COM,
// all in world coordinates) applied to a spatial motion [w; v]:
//   linear = m (v - c x w),  angular = Ic w + c x linear.
inline void apply_inertia(double m, const Vec3& c, const Mat3& Ic, const Vec3& w, const Vec3& v,
                          Vec3& ang, Vec3& lin) {
  lin = m * (v - c.cross(w));
  ang = Ic * w + c.cross(lin);
}

}  // namespace

RevoluteTree::RevoluteTree(const std::vector<RevoluteBody>& bodies, const Vec3& gravity)
    : gravity_(gravity) {
  if (bodies.empty()) throw std::invalid_argument("revolute tree: no bodies");
  std::vector<Mat3> P(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const RevoluteBody& b = bodies[i];
    const std::string who = "revolute tree: body " + std::to_string(i);
    if (b.parent < -1 || b.parent >= static_cast<int>(i))
      throw std::invalid_argument(who + ": parent " + std::to_string(b.parent) +
                                  ", expected -1 or a lower body index");
    if (std::abs(b.axis.norm() - 1.0) > 1e-9)
      throw std::invalid_argument(who + ": joint axis is not a unit vector");
    if (!(b.mass >= 0.0))
      throw std::invalid_argument(who + ": mass " + std::to_string(b.mass) + " kg, expected >= 0");
    P[i] = frame_with_z(b.axis);
    const Mat3 Pp = b.parent < 0 ? Mat3::Identity() : P[b.parent];
    Fixed f;
    f.parent = b.parent;
    f.R = Pp.transpose() * b.R_parent * P[i];
    f.p = Pp.transpose() * b.p_parent;
    f.mass = b.mass;
    f.com = P[i].transpose() * b.com;
    f.inertia = P[i].transpose() * b.inertia * P[i];
    fixed_.push_back(f);
  }
  work_.resize(fixed_.size());
  zero_ = Eigen::VectorXd::Zero(nq());
}

void RevoluteTree::kinematics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  const int n = nq();
  for (int i = 0; i < n; ++i) {
    const Fixed& f = fixed_[i];
    Work& w = work_[i];
    Mat3 T;
    if (f.parent < 0) {
      T = f.R;
      w.p = f.p;
    } else {
      const Work& wp = work_[f.parent];
      T.noalias() = wp.R * f.R;
      w.p.noalias() = wp.R * f.p;
      w.p += wp.p;
    }
    const double s = std::sin(q[i]), c = std::cos(q[i]);
    w.R.col(0) = c * T.col(0) + s * T.col(1);
    w.R.col(1) = c * T.col(1) - s * T.col(0);
    w.R.col(2) = T.col(2);
    w.axis = T.col(2);
    w.moment = w.p.cross(w.axis);
    const double qd = dq[i];
    if (f.parent < 0) {
      w.w = w.axis * qd;
      w.v = w.moment * qd;
      w.cw.setZero();
      w.cv.setZero();
    } else {
      const Work& wp = work_[f.parent];
      w.w = wp.w + w.axis * qd;
      w.v = wp.v + w.moment * qd;
      // v x (S qd) = [w x axis; w x moment + v x axis] qd
      w.cw = w.w.cross(w.axis) * qd;
      w.cv = (w.w.cross(w.moment) + w.v.cross(w.axis)) * qd;
    }
    w.com.noalias() = w.R * f.com;
    w.com += w.p;
    const Mat3 RI = w.R * f.inertia;
    w.Ic.noalias() = RI * w.R.transpose();
  }
}

void RevoluteTree::forward_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                    const Eigen::VectorXd& tau, Eigen::VectorXd& ddq) {
  const int n = nq();
  if (ddq.size() != n) ddq.resize(n);  // callers pass a sized vector: no allocation
  kinematics(q, dq);
  // Rigid-body inertias and bias forces v x* (I v), world frame.
  for (int i = 0; i < n; ++i) {
    const double m = fixed_[i].mass;
    Work& w = work_[i];
    const Vec3& c = w.com;
    const Mat3 cx = skew(c);
    w.IA.topLeftCorner<3, 3>() =
        w.Ic + m * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
    w.IA.topRightCorner<3, 3>() = m * cx;
    w.IA.bottomLeftCorner<3, 3>() = -m * cx;
    w.IA.bottomRightCorner<3, 3>() = m * Mat3::Identity();
    Vec3 ha, hl;
    apply_inertia(m, c, w.Ic, w.w, w.v, ha, hl);
    w.pA.head<3>() = w.w.cross(ha) + w.v.cross(hl);
    w.pA.tail<3>() = w.w.cross(hl);
  }
  // Articulated inertias, leaves to root.
  for (int i = n - 1; i >= 0; --i) {
    Work& w = work_[i];
    w.U.noalias() = w.IA.leftCols<3>() * w.axis;
    w.U.noalias() += w.IA.rightCols<3>() * w.moment;
    w.D = w.axis.dot(w.U.head<3>()) + w.moment.dot(w.U.tail<3>());
    w.u = tau[i] - (w.axis.dot(w.pA.head<3>()) + w.moment.dot(w.pA.tail<3>()));
    const int p = fixed_[i].parent;
    if (p < 0) continue;
    Work& wp = work_[p];
    const double Dinv = 1.0 / w.D;
    const Vec6 UD = w.U * Dinv;
    Mat6 Ia = w.IA;
    Ia.noalias() -= UD * w.U.transpose();
    Vec6 c6;
    c6 << w.cw, w.cv;
    wp.pA += w.pA + UD * w.u;
    wp.pA.noalias() += Ia * c6;
    wp.IA += Ia;
  }
  // Accelerations, root to leaves; the base accelerates upwards against gravity.
  // The bias terms cw, cv are reused to hold each body's spatial acceleration.
  for (int i = 0; i < n; ++i) {
    Work& w = work_[i];
    const int p = fixed_[i].parent;
    Vec3 aw, av;
    if (p < 0) {
      aw.setZero();
      av = -gravity_;
    } else {
      aw = work_[p].cw + w.cw;
      av = work_[p].cv + w.cv;
    }
    const double a = (w.u - w.U.head<3>().dot(aw) - w.U.tail<3>().dot(av)) / w.D;
    ddq[i] = a;
    w.cw = aw + w.axis * a;
    w.cv = av + w.moment * a;
  }
}

void RevoluteTree::inverse_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                    const Eigen::VectorXd& ddq, Eigen::VectorXd& tau) {
  computed_torque(q, dq, dq, ddq, true, tau);
}

void RevoluteTree::gravity(const Eigen::VectorXd& q, Eigen::VectorXd& g) {
  computed_torque(q, zero_, zero_, zero_, true, g);
}

void RevoluteTree::computed_torque(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                   const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                                   bool with_gravity, Eigen::VectorXd& tau) {
  const int n = nq();
  if (tau.size() != n) tau.resize(n);  // callers pass a sized vector: no allocation
  kinematics(q, dq);
  // Reference velocities vr and accelerations ar = J a + Jdot v, root to leaves, and the
  // body forces  f = I ar + B(I, v) vr;  forces are accumulated in pA, accelerations
  // kept in cw, cv.
  for (int i = 0; i < n; ++i) {
    Work& w = work_[i];
    const int p = fixed_[i].parent;
    const double vj = v[i], aj = a[i];
    // (v x S) vj, with the actual body velocity v.
    Vec3 aw = w.axis * aj + w.w.cross(w.axis) * vj;
    Vec3 av = w.moment * aj + (w.w.cross(w.moment) + w.v.cross(w.axis)) * vj;
    w.wr = w.axis * vj;
    w.vr = w.moment * vj;
    if (p < 0) {
      if (with_gravity) av -= gravity_;
    } else {
      const Work& wp = work_[p];
      aw += wp.cw;
      av += wp.cv;
      w.wr += wp.wr;
      w.vr += wp.vr;
    }
    w.cw = aw;
    w.cv = av;
    const double m = fixed_[i].mass;
    // B(I, v) vr = 1/2 (v x* (I vr) - I (v x vr) + vr x* (I v))
    const Vec3 xw = w.w.cross(w.wr), xv = w.w.cross(w.vr) + w.v.cross(w.wr);
    Vec3 fa, fl, hra, hrl, ha, hl;
    apply_inertia(m, w.com, w.Ic, aw - 0.5 * xw, av - 0.5 * xv, fa, fl);
    apply_inertia(m, w.com, w.Ic, w.wr, w.vr, hra, hrl);
    apply_inertia(m, w.com, w.Ic, w.w, w.v, ha, hl);
    w.pA.head<3>() = fa + 0.5 * (w.w.cross(hra) + w.v.cross(hrl) + w.wr.cross(ha) + w.vr.cross(hl));
    w.pA.tail<3>() = fl + 0.5 * (w.w.cross(hrl) + w.wr.cross(hl));
  }
  // Joint torques, leaves to root.
  for (int i = n - 1; i >= 0; --i) {
    Work& w = work_[i];
    tau[i] = w.axis.dot(w.pA.head<3>()) + w.moment.dot(w.pA.tail<3>());
    const int p = fixed_[i].parent;
    if (p >= 0) work_[p].pA += w.pA;
  }
}

}  // namespace flexjoint
