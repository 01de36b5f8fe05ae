#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <stdexcept>

#include "flexjoint/link_model.hpp"
#include "flexjoint/revolute_tree.hpp"

using namespace flexjoint;

namespace {
constexpr double m1 = 1.3, m2 = 0.8, l1 = 0.55, l2 = 0.4, lc1 = 0.3, lc2 = 0.15;
constexpr double I1 = 0.021, I2 = 0.012, g0 = 9.81;

// The closed-form planar arm of make_planar2 as a revolute tree, rotated as a whole by Q
// (joint axes Q z, gravity Q (-y)).  Body 1's joint frame is additionally turned by G
// relative to body 0, with its axis, COM and inertia expressed in that turned frame,
// so the description exercises non-trivial placements and axes.
RevoluteTree planar_tree(const Eigen::Matrix3d& Q, const Eigen::Matrix3d& G) {
  using Eigen::Vector3d;
  RevoluteBody b0, b1;
  b0.parent = -1;
  b0.axis = Q * Vector3d::UnitZ();
  b0.mass = m1;
  b0.com = Q * Vector3d(lc1, 0, 0);
  // Out-of-plane inertia terms are carried by the joints and must not matter.
  b0.inertia = Q * Eigen::Vector3d(0.005, 0.007, I1).asDiagonal() * Q.transpose();
  b1.parent = 0;
  b1.R_parent = G;
  b1.p_parent = Q * Vector3d(l1, 0, 0);
  b1.axis = G.transpose() * Q * Vector3d::UnitZ();
  b1.mass = m2;
  b1.com = G.transpose() * Q * Vector3d(lc2, 0, 0);
  b1.inertia =
      G.transpose() * Q * Eigen::Vector3d(0.003, 0.002, I2).asDiagonal() * Q.transpose() * G;
  return RevoluteTree({b0, b1}, Q * Vector3d(0, -g0, 0));
}

void check_against_closed_form(RevoluteTree tree) {
  auto ref = make_planar2(m1, m2, l1, l2, lc1, lc2, I1, I2, g0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  Vec q(2), dq(2), tau(2), ddq(2), ddq_ref(2), tau_back(2), tau_ref(2);
  for (int k = 0; k < 50; ++k) {
    for (int i = 0; i < 2; ++i) {
      q[i] = 1.5 * U(rng);
      dq[i] = U(rng);
      tau[i] = 5.0 * U(rng);
    }
    tree.forward_dynamics(q, dq, tau, ddq);
    ref->forward_dynamics(q, dq, tau, ddq_ref);
    CHECK((ddq - ddq_ref).norm() <= 1e-11 * (1.0 + ddq_ref.norm()));
    tree.inverse_dynamics(q, dq, ddq, tau_back);
    ref->inverse_dynamics(q, dq, ddq, tau_ref);
    CHECK((tau_back - tau_ref).norm() <= 1e-11 * (1.0 + tau_ref.norm()));
    CHECK((tau_back - tau).norm() <= 1e-10 * (1.0 + tau.norm()));
    // M a + C(q,dq) v (+ g) with a reference velocity v != dq: the Christoffel C of the
    // closed form.
    Vec v(2), a(2);
    for (int i = 0; i < 2; ++i) {
      v[i] = U(rng);
      a[i] = 3.0 * U(rng);
    }
    for (bool grav : {true, false}) {
      tree.computed_torque(q, dq, v, a, grav, tau_back);
      ref->computed_torque(q, dq, v, a, grav, tau_ref);
      CHECK((tau_back - tau_ref).norm() <= 1e-11 * (1.0 + tau_ref.norm()));
    }
    tree.gravity(q, tau_back);
    ref->gravity(q, tau_ref);
    CHECK((tau_back - tau_ref).norm() <= 1e-11 * (1.0 + tau_ref.norm()));
  }
}
}  // namespace

TEST_CASE("revolute tree equals the closed-form planar arm (axes along z)") {
  check_against_closed_form(planar_tree(Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity()));
}

TEST_CASE("revolute tree equals the closed-form planar arm with tilted axes and frames") {
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  const Eigen::Matrix3d G =
      Eigen::AngleAxisd(-1.2, Eigen::Vector3d(0.3, -1, 0.8).normalized()).toRotationMatrix();
  check_against_closed_form(planar_tree(Q, G));
  // The axis anti-parallel to z takes the re-orientation's other branch.
  const Eigen::Matrix3d flip = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  check_against_closed_form(planar_tree(flip, Eigen::Matrix3d::Identity()));
}

TEST_CASE("revolute tree rejects malformed descriptions") {
  RevoluteBody b;
  b.mass = 1.0;
  b.inertia = Eigen::Matrix3d::Identity();
  RevoluteBody child = b;
  child.parent = 1;  // itself: not a lower index
  CHECK_THROWS_AS(RevoluteTree({b, child}, Eigen::Vector3d::Zero()), std::invalid_argument);
  RevoluteBody tilted = b;
  tilted.axis = Eigen::Vector3d(1, 1, 0);
  CHECK_THROWS_AS(RevoluteTree({tilted}, Eigen::Vector3d::Zero()), std::invalid_argument);
  CHECK_THROWS_AS(RevoluteTree({}, Eigen::Vector3d::Zero()), std::invalid_argument);
}
