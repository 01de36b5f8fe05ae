// Le-Tien & Albu-Schaeffer (DLR): cascaded control of elastic joint robots.
//
//   outer loop (CascadeOuter, e.g. 1 kHz): computed torque on the rigid-body model
//       e_q = q_d - q,  s = de_q + Lambda e_q,
//       dq_r = dq_d + Lambda e_q,  ddq_r = ddq_d + Lambda de_q
//       tau_d   = M(q) ddq_r + C(q,dq) dq_r + g(q) + K_q s                     (eq. 14)
//       theta_d = q_d + K^-1 tau_d                                           (eq. 15)
//       dtau_d (derivatives = Model, default): the exact time derivative of the law (14)
//       along the measured motion, with the link acceleration from the model,
//       ddq = M^-1 (tau_s - C dq - g): a central difference of (14) over +-eps along
//       (dq, ddq, reference derivatives); ddtau_d its backward difference over one tick;
//       (derivatives = Difference) filtered backward differences of tau_d at the outer rate;
//       dtheta_d = dq_d + K^-1 dtau_d,  ddtheta_d = ddq_d + K^-1 ddtau_d
//   inner loop (CascadeInner, e.g. 3 kHz): state feedback with a position integrator
//       u = J ddtheta_d + tau_d + K_P e + K_D de + K_I int(e) + K_T e_tau + K_S de_tau - tau_f_hat
//       e = theta_d - theta,  e_tau = tau_d - tau_s                             (eq. 10)
//   friction compensation (a component of the motor-level blocks, friction_compensation.hpp):
//   model-based LuGre with its own bristle state, or a motor-side friction observer.
//
// tau_f_hat is an estimate of the plant's friction torque tau_f (which acts on the motor
// and opposes dtheta), so the compensation adds -tau_f_hat to the command.
// Controller 1 of the paper (PID on the motor position) is MotorPID in motor_controllers.hpp.
// Nothing in step() allocates; the inner blocks call no rigid-body algorithm.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "flexjoint/block.hpp"
#include "flexjoint/friction_compensation.hpp"
#include "flexjoint/link_model.hpp"

namespace flexjoint {

// ---- outer loop -----------------------------------------------------------------------

enum class TorqueDerivatives { Model, Difference };

struct CascadeOuterOptions {
  TorqueDerivatives derivatives = TorqueDerivatives::Model;
  double diff_cutoff_hz = 0.0;   // Difference: low-pass of the differentiator; <= 0: plain
  bool link_from_torque = true;  // q = theta - K^-1 tau_s (paper), else the link encoder
  bool setpoint = false;         // tau_d = g(q_d) only, derivatives 0 (set-point control)
};

class CascadeOuter final : public Block {
 public:
  CascadeOuter(std::unique_ptr<LinkModel> model, const Vec& K, const Vec& Kq, const Vec& Lambda,
               CascadeOuterOptions opt);
  std::string kind() const override { return "cascade_outer"; }
  int n() const override { return static_cast<int>(K_.size()); }
  void configure(double Ts) override;
  void reset(const Bus& bus) override;
  void step(Bus& bus) override;
  BusContract contract() const override {
    return {channel::measurement | channel::reference, 0, channel::motor_setpoint};
  }
  void visit_log(LogVisitor& v) const override {
    v.signal("tau_d", tau_);
    v.signal("theta_d", thd_);
    v.signal("dtau_d", d_);
    v.signal("ddtau_d", dd_);
    v.signal("e_q", eq_);
  }
  // time step [s] of the model-based central differences (a fraction of Ts)
  double eps() const { return eps_; }

 private:
  // law (14) at link state (q, dq) and reference (qd, dqd, ddqd) into out (uses the
  // scratch v_, acc_); e_q and de_q of that evaluation into eq, deq if not null
  void law(const Vec& q, const Vec& dq, const Vec& qd, const Vec& dqd, const Vec& ddqd, Vec& out,
           Vec* eq, Vec* deq);
  void model_derivatives(const Bus& bus);
  std::unique_ptr<LinkModel> model_;
  Vec K_, Kq_, Lam_;
  CascadeOuterOptions opt_;
  double a_ = 0.0;  // filter pole exp(-2 pi f_c Ts)
  double eps_ = 0.0;
  Vec qh_, dqh_, eq_, deq_, v_, acc_, tau_, tau_prev_, d_, d_prev_, dd_, thd_;
  // model-based derivatives: link acceleration, reference jerk, shifted states
  Vec ddqh_, dddqd_, ddqd_prev_, f1_, f2_, qp_, dqp_, qdp_, dqdp_, ddqdp_;
  bool started_ = false;
};

// ---- inner loop -----------------------------------------------------------------------

struct StateFeedbackOptions {
  bool tracking = true;     // use reference derivatives and J ddtheta_d (else set-point form)
  bool integrators = true;  // K_I int(e) term (state of each joint, anti-windup: none)
  int hold_ticks = 1;
  bool extrapolate = true;
};

// Inner loop of the cascade (eq. 10); with tracking = false the set-point state feedback
// of Albu-Schaeffer & Hirzinger (controller 2): u = tau_d + K_P e - K_D dtheta +
// K_T e_tau - K_S dtau_s (+ K_I int e) - tau_f_hat.
class CascadeInner : public SetpointFollower {
 public:
  CascadeInner(const Vec& J, const Vec& KP, const Vec& KI, const Vec& KD, const Vec& KT,
               const Vec& KS, StateFeedbackOptions opt,
               std::shared_ptr<FrictionCompensator> friction);
  std::string kind() const override { return opt_.tracking ? "cascade_inner" : "state_feedback"; }
  int n() const override { return static_cast<int>(J_.size()); }
  void step(Bus& bus) override;
  void visit_log(LogVisitor& v) const override {
    v.signal("e_theta", e_);
    v.signal("e_tau", et_);
    v.signal("xi", xi_);
    v.signal("tau_f_hat", fhat_);
    v.signal("theta_d", thd_);
    v.signal("tau_d", td_);
  }
  const Vec& integrator_state() const { return xi_; }

 private:
  Vec J_, KP_, KI_, KD_, KT_, KS_;
  StateFeedbackOptions opt_;
  Vec e_, et_, xi_, fhat_, thd_, td_;
  void clear_state() override;
};

}  // namespace flexjoint
