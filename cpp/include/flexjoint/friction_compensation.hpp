// Friction compensation, a component of the motor-level blocks (MotorPID, CascadeInner):
// an estimate tau_f_hat of the plant's motor friction tau_f (which acts on the motor and
// opposes dtheta), so that the compensating block adds -tau_f_hat to its command.
//
//   LuGreCompensator  model-based LuGre with the controller's own parameters and bristle
//                     state (Le-Tien & Albu-Schaeffer eqs. 4-5)
//   FrictionObserver  motor-side friction observer on a nominal motor inertia B_n
//
// Nothing in estimate() or applied() allocates.
#pragma once
#include <string>
#include <vector>

#include "flexjoint/block.hpp"
#include "flexjoint/friction.hpp"

namespace flexjoint {

class FrictionCompensator {
 public:
  virtual ~FrictionCompensator() = default;
  virtual std::string kind() const = 0;
  virtual int n() const = 0;
  virtual void configure(double Ts) { Ts_ = Ts; }
  virtual void reset() = 0;
  // Estimate tau_f_hat [Nm] of the motor friction for this tick (from the measurements).
  virtual void estimate(const Bus& bus, Vec& tau_f_hat) = 0;
  // The total command u [Nm] held until the next tick (used by the observer).
  virtual void applied(const Bus& bus, const Vec& u) { (void)bus, (void)u; }

 protected:
  double Ts_ = 0.0;
};

// Model-based LuGre compensation with the controller's own (possibly wrong) parameters:
//   dz/dt = v - sigma0 |v| z / g(v, tau_s),  tau_f_hat = -(sigma0 z + sigma1 dz/dt + f_v v)
// with v the measured dtheta and tau_s the measured joint torque; z is advanced by the
// exact solution for v, tau_s held over one tick (stable for any sigma0).
class LuGreCompensator final : public FrictionCompensator {
 public:
  explicit LuGreCompensator(std::vector<FrictionParams> params);
  std::string kind() const override { return "lugre"; }
  int n() const override { return static_cast<int>(p_.size()); }
  void reset() override { z_.setZero(); }
  void estimate(const Bus& bus, Vec& tau_f_hat) override;
  const Vec& z() const { return z_; }

 private:
  std::vector<FrictionParams> p_;
  Vec z_;
};

// Motor-side friction observer (momentum form, Le-Tien et al. 2010 [18] / the idea of Kim
// & Chung's motor-side DOB): with the nominal motor  B_n ddtheta + tau_s = u + tau_f
//   r = L (B_n dtheta - I),  dI/dt = u - tau_s + r,   I(0) = B_n dtheta(0)
// so that  dr/dt = L (tau_f - r): r = tau_f_hat is tau_f through a first-order low-pass
// of bandwidth L [rad/s] (exactly, if B_n = B).  Discretised with the held command u.
class FrictionObserver final : public FrictionCompensator {
 public:
  FrictionObserver(const Vec& Bn, const Vec& L);
  std::string kind() const override { return "friction_observer"; }
  int n() const override { return static_cast<int>(Bn_.size()); }
  void reset() override;
  void estimate(const Bus& bus, Vec& tau_f_hat) override;
  void applied(const Bus& bus, const Vec& u) override;

 private:
  Vec Bn_, L_, I_, r_;
  bool started_ = false;
};

}  // namespace flexjoint
