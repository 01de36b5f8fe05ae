#include "flexjoint/revolute_tree.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

// The hot loops' build: GCC vector packets on x86-64 without FMA or AVX in the flags (the
// project's build), where they reproduce Eigen's SSE2 sums bit for bit; elsewhere plain
// scalar code of the same order (Eigen's own order differs there: NEON and AVX packets, FMA).
#if defined(__GNUC__) && defined(__x86_64__) && defined(__SSE2__) && !defined(__FMA__) && \
    !defined(__AVX__)
#define FLEXJOINT_TREE_VEC 1
#pragma GCC diagnostic ignored "-Wpsabi"  // the 4-wide packets never cross a call
#else
#define FLEXJOINT_TREE_VEC 0
#endif
#if defined(__GNUC__)
#define FJ_TREE_INLINE inline __attribute__((always_inline))
#else
#define FJ_TREE_INLINE inline
#endif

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

// ---- The hot loops: kinematics and the forward-dynamics passes ----------------------------
// Written on the raw column-major storage of the Eigen blocks with hand-written products:
// the same IEEE operations, in the same order, as the Eigen 3.4 expressions they replaced
// (that formulation is kept in cpp/tests/test_revolute_tree.cpp as the reference, which
// this code equals bit for bit), with less data movement.  Eigen's fixed-size products on
// SSE2 sum each row held in a packet left to right, ((a0 + a1) + a2), and an odd last row
// (row 2 of a 3-row product, a reduction) as a0 + (a1 + a2); a 3-dot is (a0 + a1) + a2.
// Each helper names the Eigen expression it reproduces.  Packets are GCC vector types, whose
// +, -, * are the IEEE operations lane by lane; the build has no FMA, so no multiply-add is
// fused (an AVX2 clone of these loops executed 20 % fewer instructions but ran no faster on
// a Zen 2, and is not built).
namespace {

#if FLEXJOINT_TREE_VEC
typedef double v2d __attribute__((vector_size(16)));
typedef double v4d __attribute__((vector_size(32)));
FJ_TREE_INLINE v2d ld2(const double* p) {
  v2d r;
  std::memcpy(&r, p, sizeof r);
  return r;
}
FJ_TREE_INLINE v4d ld4(const double* p) {
  v4d r;
  std::memcpy(&r, p, sizeof r);
  return r;
}
FJ_TREE_INLINE void st2(double* p, v2d v) { std::memcpy(p, &v, sizeof v); }
FJ_TREE_INLINE void st4(double* p, const v4d& v) { std::memcpy(p, &v, sizeof v); }
FJ_TREE_INLINE v2d splat2(double a) { return v2d{a, a}; }
FJ_TREE_INLINE v4d splat4(double a) { return v4d{a, a, a, a}; }

// A 3x3 matrix as Eigen's SSE2 products see it: rows 0-1 of each column a packet, row 2
// a scalar.
struct Packed3 {
  v2d c01[3];
  double c2[3];
};

FJ_TREE_INLINE Packed3 load3(const double* A) {
  Packed3 P;
  for (int j = 0; j < 3; ++j) {
    P.c01[j] = ld2(A + 3 * j);
    P.c2[j] = A[3 * j + 2];
  }
  return P;
}

FJ_TREE_INLINE void store3(const Packed3& P, double* A) {
  for (int j = 0; j < 3; ++j) {
    st2(A + 3 * j, P.c01[j]);
    A[3 * j + 2] = P.c2[j];
  }
}

// y = A x  (Eigen: y.noalias() = A * x, 3x3 times 3).
FJ_TREE_INLINE void mul3(const Packed3& A, double x0, double x1, double x2, v2d& y01, double& y2) {
  y01 = (A.c01[0] * splat2(x0) + A.c01[1] * splat2(x1)) + A.c01[2] * splat2(x2);
  y2 = A.c2[0] * x0 + (A.c2[1] * x1 + A.c2[2] * x2);
}

// A B, B column-major  (Eigen: C.noalias() = A * B, 3x3), column by column.
FJ_TREE_INLINE Packed3 mul33(const Packed3& A, const double* B) {
  Packed3 C;
  for (int j = 0; j < 3; ++j) mul3(A, B[3 * j], B[3 * j + 1], B[3 * j + 2], C.c01[j], C.c2[j]);
  return C;
}
#endif

// a . b  (Eigen: a.dot(b), 3-vectors)
FJ_TREE_INLINE double dot3(const double* a, const double* b) {
  return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2];
}

// r = a x b  (Eigen: a.cross(b))
FJ_TREE_INLINE void cross3(const double* a, const double* b, double* r) {
  r[0] = a[1] * b[2] - a[2] * b[1];
  r[1] = a[2] * b[0] - a[0] * b[2];
  r[2] = a[0] * b[1] - a[1] * b[0];
}

#if !FLEXJOINT_TREE_VEC
// y = A x  (Eigen: y.noalias() = A * x, 3x3 times 3), A column-major.
FJ_TREE_INLINE void mul3(const double* A, double x0, double x1, double x2, double* y) {
  y[0] = (A[0] * x0 + A[3] * x1) + A[6] * x2;
  y[1] = (A[1] * x0 + A[4] * x1) + A[7] * x2;
  y[2] = A[2] * x0 + (A[5] * x1 + A[8] * x2);
}

// C = A B  (Eigen: C.noalias() = A * B, 3x3), column by column.
FJ_TREE_INLINE void mul33(const double* A, const double* B, double* C) {
  for (int j = 0; j < 3; ++j) mul3(A, B[3 * j], B[3 * j + 1], B[3 * j + 2], C + 3 * j);
}
#endif

// U = IA.leftCols<3>() a + IA.rightCols<3>() m  (Eigen: U.noalias() = IA.leftCols<3>() * a;
// U.noalias() += IA.rightCols<3>() * m), IA column-major 6x6: every row in a packet.
FJ_TREE_INLINE void articulated_U(const double* IA, const double* a, const double* m, double* U) {
#if FLEXJOINT_TREE_VEC
  const v4d a0 = splat4(a[0]), a1 = splat4(a[1]), a2 = splat4(a[2]);
  const v4d m0 = splat4(m[0]), m1 = splat4(m[1]), m2 = splat4(m[2]);
  st4(U, ((ld4(IA) * a0 + ld4(IA + 6) * a1) + ld4(IA + 12) * a2) +
             ((ld4(IA + 18) * m0 + ld4(IA + 24) * m1) + ld4(IA + 30) * m2));
  st2(U + 4,
      ((ld2(IA + 4) * splat2(a[0]) + ld2(IA + 10) * splat2(a[1])) + ld2(IA + 16) * splat2(a[2])) +
          ((ld2(IA + 22) * splat2(m[0]) + ld2(IA + 28) * splat2(m[1])) +
           ld2(IA + 34) * splat2(m[2])));
#else
  for (int r = 0; r < 6; ++r)
    U[r] = ((IA[r] * a[0] + IA[r + 6] * a[1]) + IA[r + 12] * a[2]) +
           ((IA[r + 18] * m[0] + IA[r + 24] * m[1]) + IA[r + 30] * m[2]);
#endif
}

// The parent's share of a body's articulated inertia and bias force (Eigen: Ia = IA;
// Ia.noalias() -= UD * U.transpose(); ppA += pA + UD * u; ppA.noalias() += Ia * c;
// pIA += Ia), Ia formed column by column and never stored: its product with c summed
// left to right over the columns, as Eigen's 6x6 product does.
FJ_TREE_INLINE void articulated_update(const double* IA, const double* U, const double* UD,
                                       const double* c, const double* pA, double u, double* pIA,
                                       double* ppA) {
#if FLEXJOINT_TREE_VEC
  const v4d ud03 = ld4(UD);
  const v2d ud45 = ld2(UD + 4);
  v4d s03 = v4d{0, 0, 0, 0};
  v2d s45 = v2d{0, 0};
  for (int k = 0; k < 6; ++k) {
    const double* col = IA + 6 * k;
    double* pcol = pIA + 6 * k;
    const v4d i03 = ld4(col) - ud03 * splat4(U[k]);
    const v2d i45 = ld2(col + 4) - ud45 * splat2(U[k]);
    if (k == 0) {
      s03 = i03 * splat4(c[0]);
      s45 = i45 * splat2(c[0]);
    } else {
      s03 = s03 + i03 * splat4(c[k]);
      s45 = s45 + i45 * splat2(c[k]);
    }
    st4(pcol, ld4(pcol) + i03);
    st2(pcol + 4, ld2(pcol + 4) + i45);
  }
  st4(ppA, (ld4(ppA) + (ld4(pA) + ud03 * splat4(u))) + s03);
  st2(ppA + 4, (ld2(ppA + 4) + (ld2(pA + 4) + ud45 * splat2(u))) + s45);
#else
  double S[6];
  for (int k = 0; k < 6; ++k) {
    const double Uk = U[k], ck = c[k];
    for (int r = 0; r < 6; ++r) {
      const double ia = IA[r + 6 * k] - UD[r] * Uk;
      S[r] = k == 0 ? ia * ck : S[r] + ia * ck;
      pIA[r + 6 * k] += ia;
    }
  }
  for (int r = 0; r < 6; ++r) {
    ppA[r] += pA[r] + UD[r] * u;
    ppA[r] += S[r];
  }
#endif
}

}  // namespace

void RevoluteTree::kinematics_kernel(const Fixed* fixed, Work* work, int n, const double* q,
                                     const double* dq) {
  // The joint angles' sines and cosines first: independent libm calls, which then
  // overlap instead of sitting in the chain of the poses (3 % of a forward dynamics).
  for (int i = 0; i < n; ++i) {
    const double qi = q[i];  // one load: sin and cos of it become one sincos call
    work[i].s = std::sin(qi);
    work[i].c = std::cos(qi);
  }
  for (int i = 0; i < n; ++i) {
    const Fixed& f = fixed[i];
    Work& w = work[i];
    double* p = w.p.data();
    // T = R_parent R_joint(0), the joint frame at q = 0 in the world (Eigen: T = wp.R * f.R;
    // p = wp.R * f.p + wp.p), then R = T Rz(q).
#if FLEXJOINT_TREE_VEC
    Packed3 T;
    if (f.parent < 0) {
      T = load3(f.R.data());
      for (int k = 0; k < 3; ++k) p[k] = f.p[k];
    } else {
      const Work& wp = work[f.parent];
      const Packed3 A = load3(wp.R.data());
      T = mul33(A, f.R.data());
      v2d t01;
      double t2;
      mul3(A, f.p[0], f.p[1], f.p[2], t01, t2);
      st2(p, t01 + ld2(wp.p.data()));
      p[2] = t2 + wp.p[2];
    }
    const double s = w.s, c = w.c;
    Packed3 R;
    const v2d cc = splat2(c), ss = splat2(s);
    R.c01[0] = cc * T.c01[0] + ss * T.c01[1];
    R.c01[1] = cc * T.c01[1] - ss * T.c01[0];
    R.c01[2] = T.c01[2];
    R.c2[0] = c * T.c2[0] + s * T.c2[1];
    R.c2[1] = c * T.c2[1] - s * T.c2[0];
    R.c2[2] = T.c2[2];
    store3(R, w.R.data());
    double* axis = w.axis.data();
    st2(axis, T.c01[2]);
    axis[2] = T.c2[2];
#else
    double T[9];
    if (f.parent < 0) {
      for (int k = 0; k < 9; ++k) T[k] = f.R.data()[k];
      for (int k = 0; k < 3; ++k) p[k] = f.p[k];
    } else {
      const Work& wp = work[f.parent];
      mul33(wp.R.data(), f.R.data(), T);
      double t[3];
      mul3(wp.R.data(), f.p[0], f.p[1], f.p[2], t);
      for (int k = 0; k < 3; ++k) p[k] = t[k] + wp.p[k];
    }
    const double s = w.s, c = w.c;
    double* R = w.R.data();
    for (int k = 0; k < 3; ++k) {
      R[k] = c * T[k] + s * T[3 + k];
      R[3 + k] = c * T[3 + k] - s * T[k];
      R[6 + k] = T[6 + k];
    }
    double* axis = w.axis.data();
    for (int k = 0; k < 3; ++k) axis[k] = T[6 + k];
#endif
    double* moment = w.moment.data();
    cross3(p, axis, moment);
    const double qd = dq[i];
    double* vw = w.w.data();
    double* vv = w.v.data();
    if (f.parent < 0) {
      for (int k = 0; k < 3; ++k) {
        vw[k] = axis[k] * qd;
        vv[k] = moment[k] * qd;
        w.cw[k] = 0.0;
        w.cv[k] = 0.0;
      }
    } else {
      const Work& wp = work[f.parent];
      for (int k = 0; k < 3; ++k) {
        vw[k] = wp.w[k] + axis[k] * qd;
        vv[k] = wp.v[k] + moment[k] * qd;
      }
      // v x (S qd) = [w x axis; w x moment + v x axis] qd
      double a[3], b[3], d[3];
      cross3(vw, axis, a);
      cross3(vw, moment, b);
      cross3(vv, axis, d);
      for (int k = 0; k < 3; ++k) {
        w.cw[k] = a[k] * qd;
        w.cv[k] = (b[k] + d[k]) * qd;
      }
    }
    // com = R f.com + p;  Ic = (R I) R^T: column j of Ic is (R I) times row j of R.
    double* Ic = w.Ic.data();
    const double* Rm = w.R.data();
#if FLEXJOINT_TREE_VEC
    v2d t01;
    double t2;
    mul3(R, f.com[0], f.com[1], f.com[2], t01, t2);
    st2(w.com.data(), t01 + ld2(p));
    w.com[2] = t2 + p[2];
    const Packed3 RI = mul33(R, f.inertia.data());
    for (int j = 0; j < 3; ++j) {
      v2d y01;
      double y2;
      mul3(RI, Rm[j], Rm[j + 3], Rm[j + 6], y01, y2);
      st2(Ic + 3 * j, y01);
      Ic[3 * j + 2] = y2;
    }
#else
    double t[3];
    mul3(R, f.com[0], f.com[1], f.com[2], t);
    for (int k = 0; k < 3; ++k) w.com[k] = t[k] + p[k];
    double RI[9];
    mul33(R, f.inertia.data(), RI);
    for (int j = 0; j < 3; ++j) mul3(RI, Rm[j], Rm[j + 3], Rm[j + 6], Ic + 3 * j);
#endif
  }
}

void RevoluteTree::passes_kernel(const Fixed* fixed, Work* work, int n, const double* gravity,
                                 const double* tau, double* ddq) {
  // Rigid-body inertias and bias forces v x* (I v), world frame:
  //   IA = [Ic + m (|c|^2 1 - c c^T), m [c]x; -m [c]x, m 1],  pA = v x* (I v).
  // The structural zeros are the products Eigen forms (m 0, -m 0: signed zeros).
  for (int i = 0; i < n; ++i) {
    const double m = fixed[i].mass;
    Work& w = work[i];
    const double* c = w.com.data();
    const double* Ic = w.Ic.data();
    double* IA = w.IA.data();  // column-major 6x6: IA(r, k) = IA[r + 6 k]
    const double sn = dot3(c, c), snz = sn * 0.0;
    const double mz = m * 0.0, nm = -m;
    for (int k = 0; k < 3; ++k)
      for (int r = 0; r < 3; ++r)
        IA[r + 6 * k] = Ic[r + 3 * k] + m * ((r == k ? sn : snz) - c[r] * c[k]);
    // [c]x = [0, -c2, c1; c2, 0, -c0; -c1, c0, 0], column-major
    const double cx[9] = {0.0, c[2], -c[1], -c[2], 0.0, c[0], c[1], -c[0], 0.0};
    for (int k = 0; k < 3; ++k)
      for (int r = 0; r < 3; ++r) {
        IA[r + 6 * (k + 3)] = m * cx[r + 3 * k];
        IA[r + 3 + 6 * k] = nm * cx[r + 3 * k];
      }
    for (int k = 3; k < 6; ++k)
      for (int r = 3; r < 6; ++r) IA[r + 6 * k] = r == k ? m : mz;
    // apply_inertia: hl = m (v - c x w), ha = Ic w + c x hl
    const double* vw = w.w.data();
    const double* vv = w.v.data();
    double cxw[3], hl[3], ha[3], t[3];
    cross3(c, vw, cxw);
    for (int k = 0; k < 3; ++k) hl[k] = m * (vv[k] - cxw[k]);
    ha[0] = (Ic[0] * vw[0] + Ic[3] * vw[1]) + Ic[6] * vw[2];
    ha[1] = (Ic[1] * vw[0] + Ic[4] * vw[1]) + Ic[7] * vw[2];
    ha[2] = Ic[2] * vw[0] + (Ic[5] * vw[1] + Ic[8] * vw[2]);
    cross3(c, hl, t);
    for (int k = 0; k < 3; ++k) ha[k] += t[k];
    double a[3], b[3];
    cross3(vw, ha, a);
    cross3(vv, hl, b);
    double* pA = w.pA.data();
    for (int k = 0; k < 3; ++k) pA[k] = a[k] + b[k];
    cross3(vw, hl, pA + 3);
  }
  // Articulated inertias, leaves to root:  U = IA S, D = S^T U, u = tau - S^T pA, and the
  // parent gets  Ia = IA - U U^T / D  and  pA + Ia c + U u / D.
  for (int i = n - 1; i >= 0; --i) {
    Work& w = work[i];
    const double* axis = w.axis.data();
    const double* moment = w.moment.data();
    double* U = w.U.data();
    articulated_U(w.IA.data(), axis, moment, U);
    w.D = dot3(axis, U) + dot3(moment, U + 3);
    const double* pA = w.pA.data();
    w.u = tau[i] - (dot3(axis, pA) + dot3(moment, pA + 3));
    const int p = fixed[i].parent;
    if (p < 0) continue;
    Work& wp = work[p];
    const double Dinv = 1.0 / w.D;
    double UD[6], c6[6];
    for (int r = 0; r < 6; ++r) UD[r] = U[r] * Dinv;
    for (int k = 0; k < 3; ++k) {
      c6[k] = w.cw[k];
      c6[k + 3] = w.cv[k];
    }
    articulated_update(w.IA.data(), U, UD, c6, pA, w.u, wp.IA.data(), wp.pA.data());
  }
  // Accelerations, root to leaves; the base accelerates upwards against gravity.
  // The bias terms cw, cv are reused to hold each body's spatial acceleration.
  for (int i = 0; i < n; ++i) {
    Work& w = work[i];
    const int p = fixed[i].parent;
    double aw[3], av[3];
    if (p < 0) {
      for (int k = 0; k < 3; ++k) {
        aw[k] = 0.0;
        av[k] = -gravity[k];
      }
    } else {
      for (int k = 0; k < 3; ++k) {
        aw[k] = work[p].cw[k] + w.cw[k];
        av[k] = work[p].cv[k] + w.cv[k];
      }
    }
    const double* U = w.U.data();
    const double a = (w.u - dot3(U, aw) - dot3(U + 3, av)) / w.D;
    ddq[i] = a;
    for (int k = 0; k < 3; ++k) {
      w.cw[k] = aw[k] + w.axis[k] * a;
      w.cv[k] = av[k] + w.moment[k] * a;
    }
  }
}

void RevoluteTree::kinematics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq) {
  kinematics_kernel(fixed_.data(), work_.data(), nq(), q.data(), dq.data());
}

void RevoluteTree::forward_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                    const Eigen::VectorXd& tau, Eigen::VectorXd& ddq) {
  const int n = nq();
  if (ddq.size() != n) ddq.resize(n);  // callers pass a sized vector: no allocation
  kinematics(q, dq);
  passes_kernel(fixed_.data(), work_.data(), n, gravity_.data(), tau.data(), ddq.data());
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
