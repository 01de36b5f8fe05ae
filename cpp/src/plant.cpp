#include "flexjoint/plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "flexjoint/checks.hpp"

// The hot loops below run over n joints, n small (1..7): GCC's loop versioning for
// vectorisation and its memcpy pattern replacement cost more than they save there.
#if defined(__GNUC__) && !defined(__clang__)
#define FJ_SMALL_LOOPS \
  __attribute__((optimize("no-tree-vectorize", "no-tree-loop-distribute-patterns")))
#else
#define FJ_SMALL_LOOPS
#endif
#if defined(__GNUC__)
#define FJ_INLINE inline __attribute__((always_inline))
#else
#define FJ_INLINE inline
#endif

namespace flexjoint {

namespace {
// phi_k(c) = sum_j c^j / (j + k)!  (phi_1 = (e^c - 1)/c, phi_2 = (e^c - 1 - c)/c^2,
// phi_3 = (e^c - 1 - c - c^2/2)/c^3), by Taylor series near 0 (no cancellation);
// em1 = e^c - 1 is given by the caller.
// 1 / k! for k = 0..18 (Horner coefficients of the phi series).
// clang-format off
constexpr double kInvFact[19] = {
    1.0, 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040, 1.0 / 40320,
    1.0 / 362880, 1.0 / 3628800, 1.0 / 39916800, 1.0 / 479001600, 1.0 / 6227020800.0,
    1.0 / 87178291200.0, 1.0 / 1307674368000.0, 1.0 / 20922789888000.0,
    1.0 / 355687428096000.0, 1.0 / 6402373705728000.0};
// clang-format on

// Smallest number of Taylor terms m (j = 0..m-1) with |c|^m / (m+1)! < 0.5e-17: the
// truncation error relative to phi_k(c) is below 1e-17 for every k >= 1 (k = 1 is the
// worst case).  kTermLimit[m] = (0.5e-17 (m+1)!)^(1/m), rounded down.
// clang-format off
constexpr double kTermLimit[17] = {
    0.0,     1e-17,   5.47e-9, 4.93e-6, 1.56e-4, 1.29e-3, 5.41e-3, 1.53e-2, 3.40e-2,
    6.40e-2, 1.07e-1, 1.64e-1, 2.36e-1, 3.24e-1, 4.26e-1, 5.42e-1, 6.73e-1};
// clang-format on

inline int taylor_terms(double abs_c) {
  int m = 1;
  while (m < 16 && !(abs_c < kTermLimit[m])) ++m;
  return m;
}

// Horner sum_{j<m} c^j / (j+k)! of phi_k for k = 1, 2, 3 (m >= 1).
inline void phi123_series(double c, int m, double& p1, double& p2, double& p3) {
  double s1 = kInvFact[m], s2 = kInvFact[m + 1], s3 = kInvFact[m + 2];
  for (int j = m - 2; j >= 0; --j) {
    s1 = s1 * c + kInvFact[j + 1];
    s2 = s2 * c + kInvFact[j + 2];
    s3 = s3 * c + kInvFact[j + 3];
  }
  p1 = s1;
  p2 = s2;
  p3 = s3;
}

// The drive and friction part of one joint's right-hand side at (q, dq, theta, dtheta, z)
// with the frozen bristle rate a0 taken out of dz: the joint torque tau_s, the motor
// acceleration and dz.  a_known: the bristle rate there when the caller has it (the step
// start).  The one copy of these formulas for rhs_split and the joint-by-joint step.
struct JointForces {
  double tau_s, ddth, dz;
};

FJ_INLINE JointForces joint_forces(const DriveParams& d, const FrictionParams& f,
                                   const FrictionLevelCache& cache, double inv_B, double qi,
                                   double dqi, double th, double v, double z, double tau_m,
                                   double ext_m, double a0, const double* a_known) {
  const double tau_s = d.K * (th - qi) + d.D * (v - dqi);
  double tau_f, dz = 0.0;
  if (f.kind == FrictionKind::LuGre) {
    const double a = a_known ? *a_known : lugre_rate(f, v, tau_s, &cache);
    const double zdot = v - a * z;
    tau_f = lugre_torque(f, z, zdot, v);
    dz = v - (a - a0) * z;
  } else if (f.kind == FrictionKind::None) {
    tau_f = 0.0;
  } else if (f.kind == FrictionKind::Viscous) {
    tau_f = -f.f_v * v;
  } else {
    tau_f = static_friction(f, v, tau_s);
  }
  return {tau_s, (tau_m + tau_f - tau_s + ext_m) * inv_B, dz};
}

// ETDRK4 coefficients of one joint for the frozen bristle rate a0 and the step h:
// e^{c/2}, e^{c}, phi_1(c/2) and the weights of the final z update, c = -a0 h.
struct EtdCoefficients {
  double e_half, e_full, p1h, b1, b2, b4;
};

FJ_INLINE EtdCoefficients etd_coefficients_of(double a0, double h) {
  EtdCoefficients r;
  if (a0 == 0.0) {  // no bristle decay (at rest, or no LuGre): classic RK4 weights
    r.e_half = 1.0;
    r.e_full = 1.0;
    r.p1h = 1.0;
    r.b1 = 1.0 - 3.0 * 0.5 + 4.0 * kInvFact[3];
    r.b2 = 2.0 * 0.5 - 4.0 * kInvFact[3];
    r.b4 = 4.0 * kInvFact[3] - 0.5;
    return r;
  }
  const double c = -a0 * h;
  const double ac = std::fabs(c);
  double p1, p2, p3, em1h, em1;
  if (ac < 0.5) {
    // Taylor series (no cancellation), as few terms as |c| allows: phi_k(c) and
    // phi_1(c/2), then e^{c/2} - 1 = (c/2) phi_1(c/2) without expm1 or a division.
    const int m = taylor_terms(ac);
    phi123_series(c, m, p1, p2, p3);
    const double ch = 0.5 * c;
    double s = kInvFact[m];
    for (int j = m - 2; j >= 0; --j) s = s * ch + kInvFact[j + 1];
    r.p1h = s;  // phi_1(c/2)
    em1h = ch * s;
    em1 = em1h * (2.0 + em1h);  // e^{c} - 1
  } else {
    em1h = std::expm1(0.5 * c);  // e^{c/2} - 1
    em1 = em1h * (2.0 + em1h);   // e^{c} - 1
    p1 = em1 / c;
    p2 = (em1 - c) / (c * c);
    p3 = (em1 - c - 0.5 * c * c) / (c * c * c);
    r.p1h = em1h / (0.5 * c);  // phi_1(c/2)
  }
  r.e_half = 1.0 + em1h;
  r.e_full = 1.0 + em1;
  r.b1 = p1 - 3.0 * p2 + 4.0 * p3;
  r.b2 = 2.0 * p2 - 4.0 * p3;
  r.b4 = 4.0 * p3 - p2;
  return r;
}
}  // namespace

void check_friction(const FrictionParams& p, const std::string& where) {
  const int kind = static_cast<int>(p.kind);
  if (kind < 0 || kind > static_cast<int>(FrictionKind::LuGre))
    throw std::invalid_argument(where + ".kind: got " + std::to_string(kind) +
                                ", expected a FrictionKind (0..4)");
  check_nonnegative(where + ".f_v", p.f_v, "Nm s/rad");
  check_nonnegative(where + ".f_c", p.f_c, "Nm");
  check_nonnegative(where + ".f_s", p.f_s, "Nm");
  check_positive(where + ".v_s", p.v_s, "rad/s");
  check_nonnegative(where + ".f_l", p.f_l, "-");
  check_nonnegative(where + ".sigma1", p.sigma1, "Nm s/rad");
  check_positive(where + ".v_eps", p.v_eps, "rad/s");
  if (p.kind == FrictionKind::LuGre)
    check_positive(where + ".sigma0", p.sigma0, "Nm/rad");
  else
    check_nonnegative(where + ".sigma0", p.sigma0, "Nm/rad");
}

void PlantInputs::resize(int n) {
  tau_m.setZero(n);
  tau_ext_l.setZero(n);
  tau_ext_m.setZero(n);
  for (Vec* v : {&tau_ext_l_mid, &tau_ext_l_end, &tau_ext_m_mid, &tau_ext_m_end}) v->setZero(n);
  ext_varying = false;
}

void PlantOutputs::resize(int n) {
  tau_s.setZero(n);
  dtau_s.setZero(n);
  tau_f.setZero(n);
}

Plant::Plant(std::unique_ptr<LinkModel> link, std::vector<DriveParams> drives,
             std::vector<FrictionParams> friction)
    : link_(std::move(link)), drives_(std::move(drives)), friction_(std::move(friction)) {
  n_ = link_->nq();
  if (drives_.size() != static_cast<std::size_t>(n_))
    throw std::invalid_argument("drives: expected " + std::to_string(n_) + " joints, got " +
                                std::to_string(drives_.size()));
  if (friction_.size() != static_cast<std::size_t>(n_))
    throw std::invalid_argument("friction: expected " + std::to_string(n_) + " joints, got " +
                                std::to_string(friction_.size()));
  for (int i = 0; i < n_; ++i) {
    const std::string d = "drives[" + std::to_string(i) + "]";
    check_positive(d + ".B", drives_[i].B, "kg m^2");
    check_positive(d + ".K", drives_[i].K, "Nm/rad");
    check_nonnegative(d + ".D", drives_[i].D, "Nm s/rad");
    if (!(drives_[i].tau_max >= 0.0) || !std::isfinite(drives_[i].tau_max))
      bad_parameter(d + ".tau_max", drives_[i].tau_max, "a finite number >= 0 (0: unlimited)",
                    "Nm");
    check_friction(friction_[i], "friction[" + std::to_string(i) + "]");
    if (friction_[i].kind == FrictionKind::LuGre) any_lugre_ = true;
    inv_B_.push_back(1.0 / drives_[i].B);
    level_cache_.push_back(friction_level_cache(friction_[i]));
  }
  if (const Vec* w = link_->decoupled_inverse_inertia()) {
    if (w->size() != n_) throw std::invalid_argument("link: inverse inertia of the wrong size");
    inv_J_.assign(w->data(), w->data() + n_);
    decoupled_ = true;
  }
  const int N = 5 * n_;
  for (Vec* v : {&k1_, &k2_, &k3_, &k4_, &xs_}) v->setZero(N);
  for (Vec* v : {&a0_, &e_half_, &e_full_, &p1h_, &b1_, &b2_, &b4_, &za_, &q_, &dq_, &ddq_,
                 &tau_link_, &tau_s_})
    v->setZero(n_);
}

void Plant::saturate(const Vec& u, Vec& tau_m) const {
  for (int i = 0; i < n_; ++i) {
    const double lim = drives_[i].tau_max;
    double v = u[i];
    if (lim > 0.0) v = v > lim ? lim : (v < -lim ? -lim : v);
    tau_m[i] = v;
  }
}

FJ_SMALL_LOOPS void Plant::rhs_split(const double* x, const PlantInputs& in,
                                     const double* __restrict a0, double* __restrict dx,
                                     const double* a_known, int stage_time) {
  const int n = n_;
  const double* __restrict tau_m = in.tau_m.data();
  // External torques at the stage time: 0 = step start, 1 = middle, 2 = end.
  const bool vary = in.ext_varying && stage_time > 0;
  const double* __restrict ext_l =
      !vary ? in.tau_ext_l.data()
            : (stage_time == 1 ? in.tau_ext_l_mid.data() : in.tau_ext_l_end.data());
  const double* __restrict ext_m =
      !vary ? in.tau_ext_m.data()
            : (stage_time == 1 ? in.tau_ext_m_mid.data() : in.tau_ext_m_end.data());
  double* q = q_.data();
  double* dq = dq_.data();
  double* tl = tau_link_.data();
  for (int i = 0; i < n; ++i) {
    const double qi = x[i], dqi = x[n + i], th = x[2 * n + i], v = x[3 * n + i];
    const JointForces j =
        joint_forces(drives_[i], friction_[i], level_cache_[i], inv_B_[i], qi, dqi, th, v,
                     x[4 * n + i], tau_m[i], ext_m[i], a0[i], a_known ? a_known + i : nullptr);
    q[i] = qi;
    dq[i] = dqi;
    tl[i] = j.tau_s + ext_l[i];
    dx[2 * n + i] = v;
    dx[3 * n + i] = j.ddth;
    dx[4 * n + i] = j.dz;
  }
  link_->forward_dynamics(q_, dq_, tau_link_, ddq_);
  const double* __restrict ddq = ddq_.data();
  for (int i = 0; i < n; ++i) {
    dx[i] = x[n + i];
    dx[n + i] = ddq[i];
  }
}

void Plant::derivative(const Vec& x, const PlantInputs& in, Vec& dx) {
  a0_.setZero();
  dx.resize(5 * n_);
  rhs_split(x.data(), in, a0_.data(), dx.data());
}

void Plant::etd_coefficients(int i, double a0, double h) {
  a0_[i] = a0;
  const EtdCoefficients c = etd_coefficients_of(a0, h);
  e_half_[i] = c.e_half;
  e_full_[i] = c.e_full;
  p1h_[i] = c.p1h;
  b1_[i] = c.b1;
  b2_[i] = c.b2;
  b4_[i] = c.b4;
}

FJ_SMALL_LOOPS void Plant::step_rk4(double h, const PlantInputs& in, Vec& xv) {
  // Exponential RK4 (Cox & Matthews 2002, "ETDRK4"): the bristle decay -a0 z, with
  // a0 = sigma0 |v| / g frozen at the start of the step, is integrated exactly
  // through the phi functions; every other state takes classic RK4 (ETDRK4 reduces
  // to it for a0 = 0).  Exact for constant forcing of z, so the quasi-steady sliding
  // bristle z = g/sigma0 carries no O((a0 h)^4) bias: stable and accurate for stiff
  // bristles (a0 h of order 1).  See docs/engine.md for the stage formulas.
  const int n = n_;
  const int z0 = 4 * n;
  double* __restrict x = xv.data();
  for (int i = 0; i < n; ++i) {
    const FrictionParams& f = friction_[i];
    double a0 = 0.0;
    if (f.kind == FrictionKind::LuGre) {
      const double v = x[3 * n + i];
      const double tau_s = drives_[i].K * (x[2 * n + i] - x[i]) + drives_[i].D * (v - x[n + i]);
      a0 = lugre_rate(f, v, tau_s, &level_cache_[i]);
    }
    etd_coefficients(i, a0, h);
  }
  double* __restrict k1 = k1_.data();
  double* __restrict k2 = k2_.data();
  double* __restrict k3 = k3_.data();
  double* __restrict k4 = k4_.data();
  double* __restrict xs = xs_.data();
  double* __restrict za = za_.data();
  const double* a0 = a0_.data();
  const double* eh = e_half_.data();
  const double* p1h = p1h_.data();
  const double hh = 0.5 * h;
  const int n2 = 2 * n, n3 = 3 * n;
  // Stage states, one joint at a time (n is small: no vector-loop set-up); they round
  // exactly as x + (h/2) k etc. written with Eigen.
  rhs_split(x, in, a0, k1, a0);  // at the step start a = a0
  for (int i = 0; i < n; ++i) {
    xs[i] = x[i] + hh * k1[i];
    xs[n + i] = x[n + i] + hh * k1[n + i];
    xs[n2 + i] = x[n2 + i] + hh * k1[n2 + i];
    xs[n3 + i] = x[n3 + i] + hh * k1[n3 + i];
    za[i] = eh[i] * x[z0 + i] + hh * p1h[i] * k1[z0 + i];
    xs[z0 + i] = za[i];
  }
  rhs_split(xs, in, a0, k2, nullptr, 1);
  for (int i = 0; i < n; ++i) {
    xs[i] = x[i] + hh * k2[i];
    xs[n + i] = x[n + i] + hh * k2[n + i];
    xs[n2 + i] = x[n2 + i] + hh * k2[n2 + i];
    xs[n3 + i] = x[n3 + i] + hh * k2[n3 + i];
    xs[z0 + i] = eh[i] * x[z0 + i] + hh * p1h[i] * k2[z0 + i];
  }
  rhs_split(xs, in, a0, k3, nullptr, 1);
  for (int i = 0; i < n; ++i) {
    xs[i] = x[i] + h * k3[i];
    xs[n + i] = x[n + i] + h * k3[n + i];
    xs[n2 + i] = x[n2 + i] + h * k3[n2 + i];
    xs[n3 + i] = x[n3 + i] + h * k3[n3 + i];
    xs[z0 + i] = eh[i] * za[i] + hh * p1h[i] * (2.0 * k3[z0 + i] - k1[z0 + i]);
  }
  rhs_split(xs, in, a0, k4, nullptr, 2);
  const double h6 = h / 6.0;
  const double* ef = e_full_.data();
  const double* b1 = b1_.data();
  const double* b2 = b2_.data();
  const double* b4 = b4_.data();
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < z0; j += n) x[j] += h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    const int j = z0 + i;
    x[j] = ef[i] * x[j] + h * (b1[i] * k1[j] + b2[i] * (k2[j] + k3[j]) + b4[i] * k4[j]);
  }
}

namespace {
// The right-hand side of one joint of a decoupled link (rhs_split for one joint, the same
// operations): ds = (dq, ddq, dtheta, ddtheta, dz) at s = (q, dq, theta, dtheta, z).
struct JointRate {
  double dq, ddq, dth, ddth, dz;
};

FJ_INLINE JointRate joint_rhs(const DriveParams& d, const FrictionParams& f,
                              const FrictionLevelCache& cache, double inv_B, double inv_J,
                              const double* s, double tau_m, double ext_l, double ext_m, double a0,
                              const double* a_known) {
  const JointForces j =
      joint_forces(d, f, cache, inv_B, s[0], s[1], s[2], s[3], s[4], tau_m, ext_m, a0, a_known);
  return {s[1], (j.tau_s + ext_l) * inv_J, s[3], j.ddth, j.dz};
}
}  // namespace

FJ_SMALL_LOOPS void Plant::step_rk4_decoupled(double h, const PlantInputs& in, Vec& xv) {
  // step_rk4 for a link whose joints are independent inertias (decoupled_inverse_inertia):
  // each joint's whole step in registers, no forward-dynamics call, no stage arrays.  The
  // same operations in the same order as step_rk4, so the same numbers to the last bit.
  const int n = n_;
  double* __restrict x = xv.data();
  const double hh = 0.5 * h;
  const double h6 = h / 6.0;
  const bool vary = in.ext_varying;
  for (int i = 0; i < n; ++i) {
    const DriveParams& d = drives_[i];
    const FrictionParams& f = friction_[i];
    const FrictionLevelCache& cache = level_cache_[i];
    const double inv_B = inv_B_[i], inv_J = inv_J_[i];
    const double tau_m = in.tau_m[i];
    const double l0 = in.tau_ext_l[i], m0 = in.tau_ext_m[i];
    const double l1 = vary ? in.tau_ext_l_mid[i] : l0, l2 = vary ? in.tau_ext_l_end[i] : l0;
    const double m1 = vary ? in.tau_ext_m_mid[i] : m0, m2 = vary ? in.tau_ext_m_end[i] : m0;
    const double s0[5] = {x[i], x[n + i], x[2 * n + i], x[3 * n + i], x[4 * n + i]};
    double a0 = 0.0;
    if (f.kind == FrictionKind::LuGre) {
      const double v = s0[3];
      const double tau_s = d.K * (s0[2] - s0[0]) + d.D * (v - s0[1]);
      a0 = lugre_rate(f, v, tau_s, &cache);
    }
    const EtdCoefficients c = etd_coefficients_of(a0, h);
    const double eh = c.e_half, p1h = c.p1h;
    const JointRate k1 = joint_rhs(d, f, cache, inv_B, inv_J, s0, tau_m, l0, m0, a0, &a0);
    const double za = eh * s0[4] + hh * p1h * k1.dz;
    const double sa[5] = {s0[0] + hh * k1.dq, s0[1] + hh * k1.ddq, s0[2] + hh * k1.dth,
                          s0[3] + hh * k1.ddth, za};
    const JointRate k2 = joint_rhs(d, f, cache, inv_B, inv_J, sa, tau_m, l1, m1, a0, nullptr);
    const double sb[5] = {s0[0] + hh * k2.dq, s0[1] + hh * k2.ddq, s0[2] + hh * k2.dth,
                          s0[3] + hh * k2.ddth, eh * s0[4] + hh * p1h * k2.dz};
    const JointRate k3 = joint_rhs(d, f, cache, inv_B, inv_J, sb, tau_m, l1, m1, a0, nullptr);
    const double sc[5] = {s0[0] + h * k3.dq, s0[1] + h * k3.ddq, s0[2] + h * k3.dth,
                          s0[3] + h * k3.ddth, eh * za + hh * p1h * (2.0 * k3.dz - k1.dz)};
    const JointRate k4 = joint_rhs(d, f, cache, inv_B, inv_J, sc, tau_m, l2, m2, a0, nullptr);
    x[i] = s0[0] + h6 * (k1.dq + 2.0 * k2.dq + 2.0 * k3.dq + k4.dq);
    x[n + i] = s0[1] + h6 * (k1.ddq + 2.0 * k2.ddq + 2.0 * k3.ddq + k4.ddq);
    x[2 * n + i] = s0[2] + h6 * (k1.dth + 2.0 * k2.dth + 2.0 * k3.dth + k4.dth);
    x[3 * n + i] = s0[3] + h6 * (k1.ddth + 2.0 * k2.ddth + 2.0 * k3.ddth + k4.ddth);
    x[4 * n + i] = c.e_full * s0[4] + h * (c.b1 * k1.dz + c.b2 * (k2.dz + k3.dz) + c.b4 * k4.dz);
  }
}

void Plant::step(Integrator method, double h, const PlantInputs& in, Vec& x) {
  const int n = n_;
  if (method == Integrator::RK4) {
    if (decoupled_)
      step_rk4_decoupled(h, in, x);
    else
      step_rk4(h, in, x);
    return;
  }
  // Semi-implicit (symplectic) Euler: velocities from forces at the current positions,
  // positions from the new velocities; the bristle state takes the exact exponential
  // update for the current velocity and joint torque, so it never overshoots its steady
  // value g(v)/sigma0 however stiff.  One forward-dynamics call per step.
  for (int i = 0; i < n; ++i) {
    const DriveParams& d = drives_[i];
    const FrictionParams& f = friction_[i];
    const double q = x[i], dq = x[n + i], th = x[2 * n + i], v = x[3 * n + i];
    const double tau_s = d.K * (th - q) + d.D * (v - dq);
    double tau_f;
    if (f.kind == FrictionKind::LuGre) {
      const double z = x[4 * n + i];
      const double a = lugre_rate(f, v, tau_s);
      const double ah = a * h;
      const double phi = ah > 1e-9 ? -std::expm1(-ah) / a : h * (1.0 - 0.5 * ah);
      const double z_new = z + (v - a * z) * phi;
      const double zdot = (z_new - z) / h;
      tau_f = lugre_torque(f, z_new, zdot, v);
      x[4 * n + i] = z_new;
    } else {
      tau_f = static_friction(f, v, tau_s);
    }
    q_[i] = q;
    dq_[i] = dq;
    tau_link_[i] = tau_s + in.tau_ext_l[i];
    const double ddth = (in.tau_m[i] + tau_f - tau_s + in.tau_ext_m[i]) / d.B;
    x[3 * n + i] = v + h * ddth;
    x[2 * n + i] = th + h * x[3 * n + i];
  }
  link_->forward_dynamics(q_, dq_, tau_link_, ddq_);
  for (int i = 0; i < n; ++i) {
    x[n + i] += h * ddq_[i];
    x[i] += h * x[n + i];
  }
}

void Plant::outputs(const Vec& x, PlantOutputs& out) {
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    const DriveParams& d = drives_[i];
    const FrictionParams& f = friction_[i];
    const double q = x[i], dq = x[n + i], th = x[2 * n + i], v = x[3 * n + i];
    const double tau_s = d.K * (th - q) + d.D * (v - dq);
    out.tau_s[i] = tau_s;
    out.dtau_s[i] = d.K * (v - dq);
    if (f.kind == FrictionKind::LuGre) {
      const double z = x[4 * n + i];
      const double zdot = v - lugre_rate(f, v, tau_s) * z;
      out.tau_f[i] = lugre_torque(f, z, zdot, v);
    } else {
      out.tau_f[i] = static_friction(f, v, tau_s);
    }
  }
}

void Plant::joint_torques(const Vec& x, PlantOutputs& out) const {
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    const DriveParams& d = drives_[i];
    const double q = x[i], dq = x[n + i], th = x[2 * n + i], v = x[3 * n + i];
    out.tau_s[i] = d.K * (th - q) + d.D * (v - dq);
    out.dtau_s[i] = d.K * (v - dq);
  }
}

double Plant::energy(const Vec& x) {
  const int n = n_;
  Mat M;
  q_ = x.head(n);
  dq_ = x.segment(n, n);
  link_->mass_matrix(q_, M);
  double E = 0.5 * dq_.dot(M * dq_) + link_->potential_energy(q_);
  for (int i = 0; i < n; ++i) {
    const double v = x[3 * n + i], dth = x[2 * n + i] - x[i];
    E += 0.5 * drives_[i].B * v * v + 0.5 * drives_[i].K * dth * dth;
  }
  return E;
}

}  // namespace flexjoint
