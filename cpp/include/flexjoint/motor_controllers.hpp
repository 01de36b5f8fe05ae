// Motor-level controllers: feedback on the motor position (the motor set-point theta_d of an
// outer block on the bus, or the link reference q_d when there is none).
//
//   MotorPD           u = -K_C (theta - theta_d) - K_D (dtheta [- dtheta_d])
//                     (motor-side PD / impedance, Kim & Chung)
//   GravityCompPD     tau_m = -K_C (theta - theta_d) - K_D dtheta + g(q_d),
//                     theta_d = q_d + K^-1 g(q_d)                           (Kim & Chung eq. 43)
//   InertiaReshaping  tau_m = r tau_c + (1 - r) tau_s,  r = B / B_theta     (Kim & Chung eq. 42)
//                     around any motor-level controller producing tau_c
//   MotorPID          u = tau_ff + K_P e + K_I int(e) + K_D de - tau_f_hat
//                     (Le-Tien & Albu-Schaeffer, controller 1)
//
// Wrappers (InertiaReshaping) hold the wrapped block and run it at their own tick; its
// logged signals are appended to theirs as "<inner kind>.<name>".
// Nothing in step() allocates.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "flexjoint/block.hpp"
#include "flexjoint/friction_compensation.hpp"
#include "flexjoint/link_model.hpp"

namespace flexjoint {

// Motor-side PD / impedance:  u = -K_C (theta - theta_d) - K_D (dtheta - dtheta_d)
// (dtheta_d only with use_setpoint_velocity).  theta_d is the motor set-point of an outer
// block if one wrote it, otherwise the link reference q_d.
class MotorPD : public Block {
 public:
  MotorPD(const Vec& Kc, const Vec& Kd, bool use_setpoint_velocity = false);
  std::string kind() const override { return "motor_pd"; }
  int n() const override { return static_cast<int>(Kc_.size()); }
  void reset(const Bus&) override;
  void step(Bus& bus) override;
  // theta_d (and dtheta_d with use_setpoint_velocity) if a block before writes them, else
  // q_d (dq_d).
  BusContract contract() const override {
    return {channel::measurement | channel::reference,
            channel::theta_d | (use_dsp_ ? channel::dtheta_d : 0u), channel::u};
  }
  void visit_log(LogVisitor& v) const override { v.signal("e_theta", e_); }

 private:
  Vec Kc_, Kd_, e_;
  bool use_dsp_;
};

// PD on the motor position plus gravity compensation at the desired link position.
// Writes the motor set-point for inner/outer-aware blocks: theta_d, dtheta_d = dq_d,
// ddtheta_d = ddq_d, tau_d = g(q_d), dtau_d = 0 (channel::motor_setpoint).
class GravityCompPD : public Block {
 public:
  // Kc [Nm/rad], Kd [Nm s/rad], K joint stiffness [Nm/rad] (> 0), model: link model whose
  // gravity g(q_d) is used (cloned: the block owns its copy and workspace).
  GravityCompPD(const Vec& Kc, const Vec& Kd, const Vec& K, const LinkModel& model);
  std::string kind() const override { return "gravity_comp_pd"; }
  int n() const override { return static_cast<int>(Kc_.size()); }
  void reset(const Bus&) override;
  void step(Bus& bus) override;
  BusContract contract() const override {
    return {channel::measurement | channel::reference, 0, channel::motor_setpoint | channel::u};
  }
  void visit_log(LogVisitor& v) const override {
    v.signal("theta_d", theta_d_);
    v.signal("g_d", g_);
    v.signal("e_theta", e_);
  }

 private:
  Vec Kc_, Kd_, K_, g_, theta_d_, e_;
  std::unique_ptr<LinkModel> model_;
};

// Inertia reshaping around any motor-level controller producing tau_c on bus.u.
class InertiaReshaping : public WrapperBlock {
 public:
  InertiaReshaping(std::shared_ptr<Block> inner, const Vec& r);
  std::string kind() const override { return "inertia_reshaping"; }
  int n() const override { return static_cast<int>(r_.size()); }
  void reset(const Bus& bus) override;
  void step(Bus& bus) override;
  void visit_log(LogVisitor& v) const override {
    v.signal("tau_c", tau_c_);
    v.signal("r", r_);
    v.wrapped(*wrapped_);
  }
  const std::shared_ptr<Block>& inner() const { return wrapped_; }

 private:
  Vec r_, tau_c_;
};

// Controller 1: PID on the motor position,
//   u = tau_ff + K_P e + K_I int(e) + K_D de - tau_f_hat,  e = theta_d - theta,
// de = dtheta_d - dtheta; tau_ff = tau_d of the outer block when `torque_feedforward`.
class MotorPID final : public SetpointFollower {
 public:
  MotorPID(const Vec& KP, const Vec& KI, const Vec& KD, bool torque_feedforward, int hold_ticks,
           std::shared_ptr<FrictionCompensator> friction);
  std::string kind() const override { return "motor_pid"; }
  int n() const override { return static_cast<int>(KP_.size()); }
  void step(Bus& bus) override;
  void visit_log(LogVisitor& v) const override {
    v.signal("e_theta", e_);
    v.signal("xi", xi_);
    v.signal("tau_f_hat", fhat_);
    v.signal("theta_d", thd_);
  }

 private:
  Vec KP_, KI_, KD_;
  bool ff_;
  Vec e_, xi_, fhat_, thd_;
  void clear_state() override;
};

}  // namespace flexjoint
