#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexjoint/batch.hpp"
#include "flexjoint/link_model.hpp"
#include "flexjoint/revolute_tree.hpp"
#include "test_util.hpp"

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

// ---- The hand-written hot loops against the Eigen formulation they replaced -------------
// EigenTree is the previous implementation of RevoluteTree's kinematics and forward
// dynamics, verbatim in its arithmetic (Eigen 3.4 products, crosses and dots), with the
// unchanged computed-torque recursion on top of that kinematics.  On the
// project's x86-64 build (SSE2 packets, no FMA) the tree must give the same bits; where
// Eigen forms other sums (AVX, FMA, NEON builds) the two agree to rounding.
#if defined(__GNUC__) && defined(__x86_64__) && defined(__SSE2__) && !defined(__FMA__) && \
    !defined(__AVX__)
#define TREE_BITWISE 1
#else
#define TREE_BITWISE 0
#endif

namespace {
using Eigen::Matrix3d;
using Eigen::Vector3d;

class EigenTree {
 public:
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  EigenTree(const std::vector<RevoluteBody>& bodies, const Vector3d& gravity) : g_(gravity) {
    std::vector<Matrix3d> P(bodies.size());
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      const RevoluteBody& b = bodies[i];
      P[i] = frame_with_z(b.axis);
      const Matrix3d Pp = b.parent < 0 ? Matrix3d::Identity() : P[b.parent];
      F f;
      f.parent = b.parent;
      f.R = Pp.transpose() * b.R_parent * P[i];
      f.p = Pp.transpose() * b.p_parent;
      f.mass = b.mass;
      f.com = P[i].transpose() * b.com;
      f.inertia = P[i].transpose() * b.inertia * P[i];
      fixed_.push_back(f);
    }
    work_.resize(fixed_.size());
  }
  void forward_dynamics(const Vec& q, const Vec& dq, const Vec& tau, Vec& ddq) {
    const int n = static_cast<int>(fixed_.size());
    kinematics(q, dq);
    for (int i = 0; i < n; ++i) {
      const double m = fixed_[i].mass;
      W& w = work_[i];
      const Vector3d& c = w.com;
      Matrix3d cx;
      cx << 0.0, -c.z(), c.y(), c.z(), 0.0, -c.x(), -c.y(), c.x(), 0.0;
      w.IA.topLeftCorner<3, 3>() =
          w.Ic + m * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
      w.IA.topRightCorner<3, 3>() = m * cx;
      w.IA.bottomLeftCorner<3, 3>() = -m * cx;
      w.IA.bottomRightCorner<3, 3>() = m * Matrix3d::Identity();
      const Vector3d hl = m * (w.v - c.cross(w.w));
      const Vector3d ha = w.Ic * w.w + c.cross(hl);
      w.pA.head<3>() = w.w.cross(ha) + w.v.cross(hl);
      w.pA.tail<3>() = w.w.cross(hl);
    }
    for (int i = n - 1; i >= 0; --i) {
      W& w = work_[i];
      w.U.noalias() = w.IA.leftCols<3>() * w.axis;
      w.U.noalias() += w.IA.rightCols<3>() * w.moment;
      w.D = w.axis.dot(w.U.head<3>()) + w.moment.dot(w.U.tail<3>());
      w.u = tau[i] - (w.axis.dot(w.pA.head<3>()) + w.moment.dot(w.pA.tail<3>()));
      const int p = fixed_[i].parent;
      if (p < 0) continue;
      W& wp = work_[p];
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
    for (int i = 0; i < n; ++i) {
      W& w = work_[i];
      const int p = fixed_[i].parent;
      Vector3d aw, av;
      if (p < 0) {
        aw.setZero();
        av = -g_;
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

  // tau = M(q) a + C(q,dq) v (+ g(q)): the unchanged Eigen recursion on this kinematics.
  void computed_torque(const Vec& q, const Vec& dq, const Vec& v, const Vec& a, bool grav,
                       Vec& tau) {
    const int n = static_cast<int>(fixed_.size());
    kinematics(q, dq);
    auto apply = [](double m, const Vector3d& c, const Matrix3d& Ic, const Vector3d& w,
                    const Vector3d& vl, Vector3d& ang, Vector3d& lin) {
      lin = m * (vl - c.cross(w));
      ang = Ic * w + c.cross(lin);
    };
    for (int i = 0; i < n; ++i) {
      W& w = work_[i];
      const int p = fixed_[i].parent;
      const double vj = v[i], aj = a[i];
      Vector3d aw = w.axis * aj + w.w.cross(w.axis) * vj;
      Vector3d av = w.moment * aj + (w.w.cross(w.moment) + w.v.cross(w.axis)) * vj;
      w.wr = w.axis * vj;
      w.vr = w.moment * vj;
      if (p < 0) {
        if (grav) av -= g_;
      } else {
        const W& wp = work_[p];
        aw += wp.cw;
        av += wp.cv;
        w.wr += wp.wr;
        w.vr += wp.vr;
      }
      w.cw = aw;
      w.cv = av;
      const double m = fixed_[i].mass;
      const Vector3d xw = w.w.cross(w.wr), xv = w.w.cross(w.vr) + w.v.cross(w.wr);
      Vector3d fa, fl, hra, hrl, ha, hl;
      apply(m, w.com, w.Ic, aw - 0.5 * xw, av - 0.5 * xv, fa, fl);
      apply(m, w.com, w.Ic, w.wr, w.vr, hra, hrl);
      apply(m, w.com, w.Ic, w.w, w.v, ha, hl);
      w.pA.head<3>() =
          fa + 0.5 * (w.w.cross(hra) + w.v.cross(hrl) + w.wr.cross(ha) + w.vr.cross(hl));
      w.pA.tail<3>() = fl + 0.5 * (w.w.cross(hrl) + w.wr.cross(hl));
    }
    for (int i = n - 1; i >= 0; --i) {
      W& w = work_[i];
      tau[i] = w.axis.dot(w.pA.head<3>()) + w.moment.dot(w.pA.tail<3>());
      const int p = fixed_[i].parent;
      if (p >= 0) work_[p].pA += w.pA;
    }
  }

 private:
  struct F {
    int parent;
    Matrix3d R;
    Vector3d p;
    double mass;
    Vector3d com;
    Matrix3d inertia;
  };
  struct W {
    Matrix3d R;
    Vector3d p, axis, moment, w, v, cw, cv, wr, vr, com;
    Matrix3d Ic;
    Mat6 IA;
    Vec6 pA, U;
    double D, u;
  };
  static Matrix3d frame_with_z(const Vector3d& k) {
    if ((k - Vector3d::UnitZ()).norm() < 1e-15) return Matrix3d::Identity();
    const Vector3d e = std::abs(k.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
    const Vector3d x = (e - e.dot(k) * k).normalized();
    Matrix3d P;
    P.col(0) = x;
    P.col(1) = k.cross(x);
    P.col(2) = k;
    return P;
  }
  void kinematics(const Vec& q, const Vec& dq) {
    for (std::size_t i = 0; i < fixed_.size(); ++i) {
      const F& f = fixed_[i];
      W& w = work_[i];
      Matrix3d T;
      if (f.parent < 0) {
        T = f.R;
        w.p = f.p;
      } else {
        const W& wp = work_[f.parent];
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
        const W& wp = work_[f.parent];
        w.w = wp.w + w.axis * qd;
        w.v = wp.v + w.moment * qd;
        w.cw = w.w.cross(w.axis) * qd;
        w.cv = (w.w.cross(w.moment) + w.v.cross(w.axis)) * qd;
      }
      w.com.noalias() = w.R * f.com;
      w.com += w.p;
      const Matrix3d RI = w.R * f.inertia;
      w.Ic.noalias() = RI * w.R.transpose();
    }
  }
  std::vector<F> fixed_;
  std::vector<W> work_;
  Vector3d g_;
};

// The Panda's seven links as Pinocchio reads them from example-robot-data's panda.urdf
// (the reduced model of panda_joint1..7): parent, joint placement R (column-major) and p,
// mass, COM, rotational inertia (column-major); every axis is the joint frame's z.
struct BodyRow {
  int parent;
  double R[9], p[3], mass, com[3], inertia[9];
};
const BodyRow kPanda[7] = {
    {-1,
     {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0},
     {0.0, 0.0, 0.333},
     4.970684,
     {0.003875, 0.002081, -0.04762},
     {0.70337, -0.000139, 0.006772, -0.000139, 0.70661, 0.019169, 0.006772, 0.019169, 0.009117}},
    {0,
     {1.0, 0.0, 0.0, 0.0, 2.220446049250313e-16, -1.0, 0.0, 1.0, 2.220446049250313e-16},
     {0.0, 0.0, 0.0},
     0.646926,
     {-0.003141, -0.02872, 0.003495},
     {0.007962, -0.003925, 0.010254, -0.003925, 0.02811, 0.000704, 0.010254, 0.000704, 0.025995}},
    {1,
     {1.0, 0.0, 0.0, 0.0, 2.220446049250313e-16, 1.0, 0.0, -1.0, 2.220446049250313e-16},
     {0.0, -0.316, 0.0},
     3.228604,
     {0.027518, 0.039252, -0.066502},
     {0.037242, -0.004761, -0.011396, -0.004761, 0.036155, -0.012805, -0.011396, -0.012805,
      0.01083}},
    {2,
     {1.0, 0.0, 0.0, 0.0, 2.220446049250313e-16, 1.0, 0.0, -1.0, 2.220446049250313e-16},
     {0.0825, 0.0, 0.0},
     3.587895,
     {-0.05316999999999998, 0.10441899999999996, 0.02745399999999999},
     {0.025853, 0.007796, -0.001332, 0.007796, 0.019552, 0.008641, -0.001332, 0.008641, 0.028323}},
    {3,
     {1.0, 0.0, 0.0, 0.0, 2.220446049250313e-16, -1.0, 0.0, 1.0, 2.220446049250313e-16},
     {-0.0825, 0.384, 0.0},
     1.225946,
     {-0.011953, 0.041065, -0.038437},
     {0.035549, -0.002117, -0.004037, -0.002117, 0.029474, 0.000229, -0.004037, 0.000229,
      0.008627}},
    {4,
     {1.0, 0.0, 0.0, 0.0, 2.220446049250313e-16, 1.0, 0.0, -1.0, 2.220446049250313e-16},
     {0.0, 0.0, 0.0},
     1.666555,
     {0.060149, -0.014117, -0.010517},
     {0.0019640000000000005, 0.000109, -0.001158, 0.000109, 0.004354, 0.000341, -0.001158, 0.000341,
      0.005433}},
    {5,
     {1.0, 0.0, 0.0, 0.0, 2.220446049250313e-16, 1.0, 0.0, -1.0, 2.220446049250313e-16},
     {0.088, 0.0, 0.0},
     1.4955219999999998,
     {0.0017208742976286579, 0.00136035441716123, 0.1004852811486558},
     {0.016529853712634626, 0.0003948922971191777, -0.0007066957106145017, 0.0003948922971191777,
      0.014107248642161839, -0.001051105327046708, -0.0007066957106145017, -0.001051105327046708,
      0.006676955556640956}},
};

std::vector<RevoluteBody> panda_bodies() {
  std::vector<RevoluteBody> out;
  for (const BodyRow& r : kPanda) {
    RevoluteBody b;
    b.parent = r.parent;
    b.R_parent = Eigen::Map<const Matrix3d>(r.R);
    b.p_parent = Eigen::Map<const Vector3d>(r.p);
    b.mass = r.mass;
    b.com = Eigen::Map<const Vector3d>(r.com);
    b.inertia = Eigen::Map<const Matrix3d>(r.inertia);
    out.push_back(b);
  }
  return out;
}

// A random tree of n bodies (a chain or branching), tilted axes and frames, full inertias.
std::vector<RevoluteBody> random_bodies(std::mt19937_64& rng, int n, bool chain) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  auto unit = [&] { return Vector3d(U(rng), U(rng), U(rng)).normalized(); };
  std::vector<RevoluteBody> out(n);
  for (int i = 0; i < n; ++i) {
    RevoluteBody& b = out[i];
    b.parent = chain ? i - 1 : (i == 0 ? -1 : static_cast<int>(rng() % (i + 1)) - 1);
    b.R_parent = Eigen::AngleAxisd(3.0 * U(rng), unit()).toRotationMatrix();
    b.p_parent = 0.3 * Vector3d(U(rng), U(rng), U(rng));
    b.axis = i % 3 == 0 ? Vector3d::UnitZ() : unit();
    b.mass = 0.5 + 2.0 * std::abs(U(rng));
    b.com = 0.1 * Vector3d(U(rng), U(rng), U(rng));
    Matrix3d A;
    for (int k = 0; k < 9; ++k) A(k) = 0.1 * U(rng);
    b.inertia = A * A.transpose() + 0.01 * Matrix3d::Identity();
  }
  return out;
}

// Forward dynamics and the computed-torque form of the tree and of EigenTree on `states`
// random states: the same bits (to rounding off the bitwise build).  Returns the number
// of results that differ.
int differing_states(const std::vector<RevoluteBody>& bodies, const Vector3d& g,
                     std::mt19937_64& rng, int states) {
  RevoluteTree tree(bodies, g);
  EigenTree ref(bodies, g);
  const int n = tree.nq();
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Vec q(n), dq(n), tau(n), v(n), a(n), a_ref(n);
  auto same = [n](const Vec& x, const Vec& y) {
#if TREE_BITWISE
    return std::memcmp(x.data(), y.data(), sizeof(double) * n) == 0;
#else
    return (x - y).norm() <= 1e-12 * (1.0 + y.norm());
#endif
  };
  int bad = 0;
  for (int k = 0; k < states; ++k) {
    for (int i = 0; i < n; ++i) {
      q[i] = 3.2 * U(rng);
      dq[i] = 3.0 * U(rng);
      tau[i] = 20.0 * U(rng);
    }
    tree.forward_dynamics(q, dq, tau, a);
    ref.forward_dynamics(q, dq, tau, a_ref);
    bad += !same(a, a_ref);
    // the kinematics is shared with the computed-torque form (and RNEA, g(q))
    for (int i = 0; i < n; ++i) v[i] = 2.0 * U(rng);
    tree.computed_torque(q, dq, v, tau, k % 2 == 0, a);
    ref.computed_torque(q, dq, v, tau, k % 2 == 0, a_ref);
    bad += !same(a, a_ref);
  }
  return bad;
}
}  // namespace

TEST_CASE("revolute tree forward dynamics: the Panda, bit for bit the Eigen formulation") {
  std::mt19937_64 rng(19);
  CHECK(differing_states(panda_bodies(), Vector3d(0, 0, -9.81), rng, 2000) == 0);
  // a tilted gravity exercises every column of the base's bias
  CHECK(differing_states(panda_bodies(), Vector3d(0.4, -1.1, -9.7), rng, 500) == 0);
}

TEST_CASE("revolute tree forward dynamics: random 7-joint trees, bit for bit") {
  std::mt19937_64 rng(7);
  for (int t = 0; t < 6; ++t) {
    const auto bodies = random_bodies(rng, 7, t % 2 == 0);
    CHECK(differing_states(bodies, Vector3d(0.1, -0.3, -9.81), rng, 1000) == 0);
  }
}

namespace {
// The batched engine's lane forward dynamics (batch_tree_forward_dynamics, lane code `code`)
// against RevoluteTree::forward_dynamics of each lane's tree, on `calls` x 4 random states:
// the number of lanes whose ddq differs in any bit.  The scalar tree and the lanes are
// compiled with different flags (the lanes: -ffp-contract=off, AVX2 clones), so this is
// the promise the batch rests on, in every build.
int lanes_differing(std::vector<RevoluteTree>& trees, const std::string& code, std::mt19937_64& rng,
                    int calls) {
  const int n = trees[0].nq();
  const RevoluteTree* lanes[4];
  for (int l = 0; l < 4; ++l) lanes[l] = &trees[l % trees.size()];
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<double> q(4 * n), dq(4 * n), tau(4 * n), ddq(4 * n);
  Vec qs(n), dqs(n), taus(n), ddqs(n);
  int bad = 0;
  for (int k = 0; k < calls; ++k) {
    for (int j = 0; j < 4 * n; ++j) {
      q[j] = 3.2 * U(rng);
      dq[j] = 3.0 * U(rng);
      tau[j] = 20.0 * U(rng);
    }
    if (k % 7 == 0) q[0] = 0.0, dq[1] = 0.0;  // zeros: signed-zero products
    batch_tree_forward_dynamics(lanes, q.data(), dq.data(), tau.data(), ddq.data(), code);
    for (int l = 0; l < 4; ++l) {
      RevoluteTree t = *lanes[l];  // (a copy: its own workspace)
      for (int i = 0; i < n; ++i) {
        qs[i] = q[i * 4 + l];
        dqs[i] = dq[i * 4 + l];
        taus[i] = tau[i * 4 + l];
      }
      t.forward_dynamics(qs, dqs, taus, ddqs);
      for (int i = 0; i < n; ++i)
        if (std::memcmp(&ddqs[i], &ddq[i * 4 + l], sizeof(double)) != 0) {
          ++bad;
          break;
        }
    }
  }
  return bad;
}

// The lane codes this CPU runs (batch_tree_forward_dynamics refuses the others).
std::vector<std::string> lane_codes() {
  std::vector<std::string> out;
  for (const char* c : {"generic", "avx2", "avx2-fma"}) {
    try {
      const RevoluteTree t(panda_bodies(), Vector3d(0, 0, -9.81));
      const RevoluteTree* four[4] = {&t, &t, &t, &t};
      double z[28] = {}, r[28];
      batch_tree_forward_dynamics(four, z, z, z, r, c);
      out.push_back(c);
    } catch (const std::invalid_argument&) {
    }
  }
  return out;
}
}  // namespace

TEST_CASE("the batch's lane forward dynamics: the Panda and random trees, bit for bit") {
  const std::vector<std::string> codes = lane_codes();
  REQUIRE(!codes.empty());
  CHECK(codes[0] == "generic");
  for (const std::string& code : codes) {
    CAPTURE(code);
    std::mt19937_64 rng(23);
    std::vector<RevoluteTree> panda{RevoluteTree(panda_bodies(), Vector3d(0, 0, -9.81))};
    CHECK(lanes_differing(panda, code, rng, 300) == 0);  // 1200 states
    // four different Pandas side by side (payloads: the last link's mass and COM moved),
    // one with a tilted gravity
    std::vector<RevoluteTree> pandas;
    for (int l = 0; l < 4; ++l) {
      auto b = panda_bodies();
      b[6].mass += 0.5 * l;
      b[6].com.z() += 0.02 * l;
      pandas.emplace_back(b, l == 3 ? Vector3d(0.4, -1.1, -9.7) : Vector3d(0, 0, -9.81));
    }
    CHECK(lanes_differing(pandas, code, rng, 300) == 0);
    // random 7-joint trees: one tree in every lane, then four different trees of one
    // branching shape
    for (int t = 0; t < 2; ++t) {
      std::vector<RevoluteTree> one{
          RevoluteTree(random_bodies(rng, 7, t == 0), Vector3d(0.1, -0.3, -9.81))};
      CHECK(lanes_differing(one, code, rng, 300) == 0);
    }
    const auto shape = random_bodies(rng, 7, false);
    std::vector<RevoluteTree> four;
    for (int l = 0; l < 4; ++l) {
      auto b = random_bodies(rng, 7, false);
      for (int i = 0; i < 7; ++i) b[i].parent = shape[i].parent;
      four.emplace_back(b, Vector3d(0.1 * l, -0.3, -9.81));
    }
    CHECK(lanes_differing(four, code, rng, 300) == 0);
  }
  // trees of another shape are refused, naming the lane
  std::mt19937_64 rng(5);
  const RevoluteTree chain(random_bodies(rng, 7, true), Vector3d(0, 0, -9.81));
  auto branched = random_bodies(rng, 7, true);
  branched[4].parent = 1;
  const RevoluteTree other(branched, Vector3d(0, 0, -9.81));
  const RevoluteTree* mixed[4] = {&chain, &chain, &other, &chain};
  double z[28] = {}, r[28];
  CHECK(flexjoint_test::error_of([&] { batch_tree_forward_dynamics(mixed, z, z, z, r); }) ==
        "trees[2]: expected a tree of trees[0]'s shape");
}
