// The flexible-joint robot (Spong's model), motor quantities on the link side:
//   M(q) ddq + C(q,dq) dq + g(q) = tau_s + tau_ext_link
//   B ddtheta + tau_s            = tau_m + tau_f + tau_ext_motor
//   tau_s = K (theta - q) + D (dtheta - dq)
// with the motor-side friction tau_f (static models, or LuGre with bristle state z):
//   dz/dt = v - sigma0 |v| z / g(v, tau_s),  tau_f = -(sigma0 z + sigma1 dz/dt + f_v v),
//   v = dtheta.
// State x = [q, dq, theta, dtheta, z] (5 n values).
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "flexjoint/friction.hpp"
#include "flexjoint/link_model.hpp"

namespace flexjoint {

struct DriveParams {
  double B = 1.0;        // reflected motor inertia [kg m^2]
  double K = 1.0;        // joint stiffness [Nm/rad]
  double D = 0.0;        // joint damping [Nm s/rad]
  double tau_max = 0.0;  // actuator torque limit [Nm], 0 = unlimited
};

// Throws std::invalid_argument naming the field ("<where>.sigma0: got -1, expected ...")
// unless every level and coefficient is finite and >= 0, v_s and v_eps are > 0 and a LuGre
// model has a positive bristle stiffness sigma0.  The Plant checks its drives (B, K > 0,
// D >= 0, 0 <= tau_max < inf, all finite) and friction models with it.
void check_friction(const FrictionParams& p, const std::string& where);

enum class Integrator : int { RK4 = 0, SemiImplicit = 1 };

struct PlantInputs {
  Vec tau_m;      // motor torque applied (after saturation) [Nm], held over the step
  Vec tau_ext_l;  // external torque on the link [Nm] at the step start
  Vec tau_ext_m;  // external torque on the motor [Nm] at the step start
  // External torques at the middle and the end of the step, used by the RK4 stages
  // when `ext_varying` is set (the engine sets it for time-varying external signals),
  // so that a smooth load keeps the integrator's fourth order.
  Vec tau_ext_l_mid, tau_ext_l_end, tau_ext_m_mid, tau_ext_m_end;
  bool ext_varying = false;
  void resize(int n);
};

// Per-step outputs besides the state (for the log).
struct PlantOutputs {
  Vec tau_s, dtau_s, tau_f;
  void resize(int n);
};

class Plant {
 public:
  Plant(std::unique_ptr<LinkModel> link, std::vector<DriveParams> drives,
        std::vector<FrictionParams> friction);
  int n() const { return n_; }
  LinkModel& link() { return *link_; }
  const std::vector<DriveParams>& drives() const { return drives_; }
  const std::vector<FrictionParams>& friction() const { return friction_; }
  // Advance the state x (5n) by h with inputs held constant.  Allocation free.
  void step(Integrator method, double h, const PlantInputs& in, Vec& x);
  // Joint torque, its rate and the friction torque at state x (for logging/sensors).
  void outputs(const Vec& x, PlantOutputs& out);
  // Only the joint torque and its rate of outputs() (out.tau_f is left as it is).
  void joint_torques(const Vec& x, PlantOutputs& out) const;
  // Continuous right-hand side dx/dt (for tests and the reference integrators).
  void derivative(const Vec& x, const PlantInputs& in, Vec& dx);
  // Total mechanical energy: kinetic (links + motors) + gravity + spring (no bristles).
  double energy(const Vec& x);
  // Saturation of the actuator.
  void saturate(const Vec& u, Vec& tau_m) const;

 private:
  // Non-stiff part for the exponential RK4 (ETDRK4): dx = f(x) with the bristle
  // rate a0 (frozen at the step start) removed from dz: dz = v - (a - a0) z.
  // a_known (optional): the bristle rates at x, already computed (the first RK4 stage
  // evaluates at the step start, where a = a0).
  // stage_time selects the external torques: 0 step start, 1 middle, 2 end.
  void rhs_split(const double* x, const PlantInputs& in, const double* a0, double* dx,
                 const double* a_known = nullptr, int stage_time = 0);
  // ETDRK4 coefficients of joint i for the frozen bristle rate a0 and step h.
  void etd_coefficients(int i, double a0, double h);
  void step_rk4(double h, const PlantInputs& in, Vec& x);
  // step_rk4 joint by joint, for a link of independent inertias (decoupled_).
  void step_rk4_decoupled(double h, const PlantInputs& in, Vec& x);
  int n_;
  std::unique_ptr<LinkModel> link_;
  std::vector<DriveParams> drives_;
  std::vector<FrictionParams> friction_;
  bool any_lugre_ = false;
  std::vector<double> inv_B_;  // 1 / B per joint (multiplications on the hot path)
  // The link's joints are independent inertias (LinkModel::decoupled_inverse_inertia):
  // 1 / J per joint, the factors of its forward dynamics.
  bool decoupled_ = false;
  std::vector<double> inv_J_;
  // Per joint: the constants of the LuGre level g on the RK4 path (friction.hpp).
  std::vector<FrictionLevelCache> level_cache_;
  // workspace
  Vec k1_, k2_, k3_, k4_, xs_, a0_, e_half_, e_full_, p1h_, b1_, b2_, b4_, za_;
  Vec q_, dq_, ddq_, tau_link_, tau_s_;
};

}  // namespace flexjoint
