// Friction compensation of the motor-level blocks (see friction_compensation.hpp).
#include "flexjoint/friction_compensation.hpp"

#include "fj_friction_observer.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "flexjoint/checks.hpp"
#include "flexjoint/plant.hpp"

namespace flexjoint {

// ---- LuGre compensation -------------------------------------------------------------

LuGreCompensator::LuGreCompensator(std::vector<FrictionParams> params) : p_(std::move(params)) {
  if (p_.empty()) throw std::invalid_argument("lugre compensation: no friction parameters");
  for (std::size_t i = 0; i < p_.size(); ++i)
    check_friction(p_[i], "lugre compensation: friction[" + std::to_string(i) + "]");
  z_.setZero(static_cast<int>(p_.size()));
}

void LuGreCompensator::estimate(const Bus& bus, Vec& fhat) {
  for (int i = 0; i < n(); ++i) {
    const fj_friction k = friction_kernel(p_[static_cast<size_t>(i)]);
    fhat[i] = fj_lugre_comp_step(&k, &z_[i], Ts_, bus.y.dtheta[i], bus.y.tau_s[i]);
  }
}

// ---- friction observer --------------------------------------------------------------

FrictionObserver::FrictionObserver(const Vec& Bn, const Vec& L) : Bn_(Bn), L_(L) {
  if (Bn.size() == 0) throw std::invalid_argument("friction observer: no joints");
  check_size(L, static_cast<int>(Bn.size()), "friction observer L");
  for (int i = 0; i < Bn.size(); ++i)
    if (!(Bn[i] > 0.0) || !(L[i] > 0.0))
      throw std::invalid_argument("friction observer: Bn and L must be positive");
  I_.setZero(Bn.size());
  r_.setZero(Bn.size());
}

void FrictionObserver::reset() {
  I_.setZero();
  r_.setZero();
  started_ = false;
}

void FrictionObserver::estimate(const Bus& bus, Vec& fhat) {
  if (!started_) {
    for (int i = 0; i < n(); ++i) {
      const fj_friction_observer p{Bn_[i], L_[i], Ts_};
      fj_friction_observer_start(&p, &I_[i], bus.y.dtheta[i]);
    }
    started_ = true;
  }
  for (int i = 0; i < n(); ++i) {
    const fj_friction_observer p{Bn_[i], L_[i], Ts_};
    r_[i] = fj_friction_observer_estimate(&p, &I_[i], bus.y.dtheta[i]);
    fhat[i] = r_[i];
  }
}

void FrictionObserver::applied(const Bus& bus, const Vec& u) {
  for (int i = 0; i < n(); ++i) {
    const fj_friction_observer p{Bn_[i], L_[i], Ts_};
    fj_friction_observer_applied(&p, &I_[i], u[i], bus.y.tau_s[i], r_[i]);
  }
}

}  // namespace flexjoint
