// Motor-side friction models: viscous, Coulomb, Stribeck and LuGre with the
// load-dependent level g(v, tau_s) = f_c + f_l |tau_s| + (f_s - f_c) exp(-(v/v_s)^2)
// (Le-Tien & Albu-Schaeffer, Table II).  All torques in Nm on the link side of the gear.
//
// The laws are the C99 kernel cpp/kernels/fj_friction.h (which the generated C embeds);
// this header adapts them to FrictionParams and adds the plant's fast level.  The plant
// and its integrators, the friction compensation of the controllers and, through the
// binding (_core.friction_level, _core.steady_friction), flexjoint.models.Friction all
// call it.
#pragma once
#include <algorithm>
#include <cmath>

#include "fj_friction.h"

namespace flexjoint {

enum class FrictionKind : int { None = 0, Viscous = 1, Coulomb = 2, Stribeck = 3, LuGre = 4 };

struct FrictionParams {
  FrictionKind kind = FrictionKind::None;
  double f_v = 0.0;     // viscous [Nm s/rad]
  double f_c = 0.0;     // Coulomb level [Nm]
  double f_s = 0.0;     // static (Stribeck) level [Nm], >= f_c
  double v_s = 0.01;    // Stribeck velocity [rad/s]
  double f_l = 0.0;     // load dependence [-]
  double sigma0 = 0.0;  // bristle stiffness [Nm/rad]
  double sigma1 = 0.0;  // bristle damping [Nm s/rad]
  double v_eps = 1e-3;  // smoothing velocity of sgn(v) for the static models [rad/s]
};

// Constants of one friction model for evaluating g on the integrators' hot path: 1 / v_s,
// and the r^2 = (v / v_s)^2 beyond which the Stribeck term (f_s - f_c) exp(-r^2) is below
// 2^-60 f_c, so that skipping it does not change g = f_c + f_l |tau_s| + ... in double.
struct FrictionLevelCache {
  double inv_vs = 0.0;
  double r2_max = HUGE_VAL;
};

inline FrictionLevelCache friction_level_cache(const FrictionParams& p) {
  FrictionLevelCache c;
  c.inv_vs = 1.0 / p.v_s;
  // exp(-r^2) |f_s - f_c| < 2^-60 f_c  <=>  r^2 > 60 ln 2 + ln(|f_s - f_c| / f_c)
  const double dfs = std::fabs(p.f_s - p.f_c);
  c.r2_max = p.f_c > 0.0 && dfs > 0.0 ? std::max(0.0, 60.0 * std::log(2.0) + std::log(dfs / p.f_c))
                                      : HUGE_VAL;
  return c;
}

// Level g(v, tau_s) [Nm] of the Stribeck curve with load dependence.  With `fast` (the
// plant's hot path) r = v * (1 / v_s) instead of v / v_s and the negligible Stribeck tail
// is skipped: the same g to within a few ulp (cpp/tests/test_friction.cpp).
inline double friction_level(const FrictionParams& p, double v, double tau_s,
                             const FrictionLevelCache* fast = nullptr) {
  if (!fast) return fj_friction_level(p.f_c, p.f_s, p.v_s, p.f_l, v, tau_s);
  double g = p.f_c + p.f_l * std::fabs(tau_s);
  if (p.f_s != p.f_c) {
    const double r = v * fast->inv_vs;
    const double r2 = r * r;
    if (r2 < fast->r2_max) g += (p.f_s - p.f_c) * std::exp(-r2);
  }
  return g;
}

// Static friction torque (acting on the motor, sign opposite to v) of the memoryless
// models; LuGre is handled with its state z by the integrators.
// The kernel's parameters of p.
inline fj_friction friction_kernel(const FrictionParams& p) {
  return fj_friction{
      static_cast<int>(p.kind), p.f_v, p.f_c, p.f_s, p.v_s, p.f_l, p.sigma0, p.sigma1, p.v_eps};
}

inline double static_friction(const FrictionParams& p, double v, double tau_s) {
  switch (p.kind) {
    case FrictionKind::Viscous:
    case FrictionKind::Coulomb:
    case FrictionKind::Stribeck: {
      const fj_friction k = friction_kernel(p);
      return fj_friction_static(&k, v, tau_s);
    }
    case FrictionKind::None:
    case FrictionKind::LuGre:
      return 0.0;
  }
  return 0.0;
}

// LuGre decay rate a = sigma0 |v| / g(v, tau_s) of  dz/dt = v - a z.
inline double lugre_rate(const FrictionParams& p, double v, double tau_s,
                         const FrictionLevelCache* fast = nullptr) {
  return fj_lugre_rate(p.sigma0, v, friction_level(p, v, tau_s, fast));
}

// LuGre friction torque tau_f = -(sigma0 z + sigma1 dz/dt + f_v v) (acting on the motor).
inline double lugre_torque(const FrictionParams& p, double z, double zdot, double v) {
  return fj_lugre_torque(p.sigma0, p.sigma1, p.f_v, z, zdot, v);
}

// Steady sliding friction of LuGre at constant v (dz/dt = 0): the Stribeck curve with load
// term, -(g(v, tau_s) sgn v + f_v v).
inline double lugre_steady_friction(const FrictionParams& p, double v, double tau_s) {
  const double g = friction_level(p, v, tau_s);
  return -(g * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0)) + p.f_v * v);
}

// Steady friction torque at constant velocity v of any model: the LuGre Stribeck curve, or
// the memoryless law of the other kinds.
inline double steady_friction(const FrictionParams& p, double v, double tau_s) {
  return p.kind == FrictionKind::LuGre ? lugre_steady_friction(p, v, tau_s)
                                       : static_friction(p, v, tau_s);
}

}  // namespace flexjoint
