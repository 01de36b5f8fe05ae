// Motor-level controllers (see motor_controllers.hpp for the laws).
#include "flexjoint/motor_controllers.hpp"

#include "fj_gravity_pd.h"
#include "fj_inertia_reshaping.h"
#include "fj_motor_pd.h"
#include "fj_motor_pid.h"

#include <stdexcept>

#include "flexjoint/checks.hpp"

namespace flexjoint {

// ---- motor PD -------------------------------------------------------------------------

MotorPD::MotorPD(const Vec& Kc, const Vec& Kd, bool use_setpoint_velocity)
    : Kc_(Kc), Kd_(Kd), use_dsp_(use_setpoint_velocity) {
  check_size(Kd, static_cast<int>(Kc.size()), "motor_pd Kd");
  e_.setZero(Kc.size());
}

void MotorPD::reset(const Bus&) { e_.setZero(); }

void MotorPD::step(Bus& bus) {
  const Vec& th_d = available(channel::theta_d) ? bus.theta_d : bus.q_d;
  const Vec& dth_d = available(channel::dtheta_d) ? bus.dtheta_d : bus.dq_d;
  for (int i = 0; i < Kc_.size(); ++i) {
    const fj_motor_pd p{Kc_[i], Kd_[i]};
    bus.u[i] = fj_motor_pd_step(&p, bus.y.theta[i], bus.y.dtheta[i], th_d[i],
                                use_dsp_ ? dth_d[i] : 0.0, &e_[i]);
  }
}

// ---- gravity compensation -------------------------------------------------------------

GravityCompPD::GravityCompPD(const Vec& Kc, const Vec& Kd, const Vec& K, const LinkModel& model)
    : Kc_(Kc), Kd_(Kd), K_(K), model_(model.clone()) {
  const int n = static_cast<int>(Kc.size());
  check_size(Kd, n, "gravity_comp_pd.Kd");
  check_size(K, n, "gravity_comp_pd.K");
  if (model_->nq() != n) throw std::invalid_argument("gravity_comp_pd.model: wrong joint count");
  for (int i = 0; i < n; ++i)
    if (!(K[i] > 0)) throw std::invalid_argument("gravity_comp_pd.K: must be positive");
  g_.setZero(n);
  theta_d_.setZero(n);
  e_.setZero(n);
}

void GravityCompPD::reset(const Bus&) {
  g_.setZero();
  theta_d_.setZero();
  e_.setZero();
}

void GravityCompPD::step(Bus& bus) {
  model_->gravity(bus.q_d, g_);
  for (int i = 0; i < Kc_.size(); ++i) {
    // eq. 43: theta_d = q_d + K^-1 g(q_d); the gravity set-point is held constant
    const fj_gravity_pd p{Kc_[i], Kd_[i], K_[i]};
    bus.u[i] = fj_gravity_pd_step(&p, bus.y.theta[i], bus.y.dtheta[i], bus.q_d[i], g_[i],
                                  &theta_d_[i], &e_[i]);
    bus.write_motor_setpoint(i, K_[i], g_[i], 0.0, 0.0);  // theta_d: the same q_d + g / K
  }
}

// ---- inertia reshaping ----------------------------------------------------------------

InertiaReshaping::InertiaReshaping(std::shared_ptr<Block> inner, const Vec& r)
    : WrapperBlock(
          check_wrapped(std::move(inner), static_cast<int>(r.size()), "inertia_reshaping")),
      r_(r) {
  for (int i = 0; i < r.size(); ++i)
    if (!(r[i] > 0)) throw std::invalid_argument("inertia_reshaping.r: must be positive");
  tau_c_.setZero(r.size());
}

void InertiaReshaping::reset(const Bus& bus) {
  wrapped_->reset(bus);
  tau_c_.setZero();
}

void InertiaReshaping::step(Bus& bus) {
  wrapped_->step(bus);
  for (int i = 0; i < r_.size(); ++i) {
    tau_c_[i] = bus.u[i];
    const fj_inertia_reshaping p{r_[i]};
    bus.u[i] = fj_inertia_reshaping_step(&p, tau_c_[i], bus.y.tau_s[i]);
  }
}

// ---- motor PID ------------------------------------------------------------------------

MotorPID::MotorPID(const Vec& KP, const Vec& KI, const Vec& KD, bool torque_feedforward,
                   int hold_ticks, std::shared_ptr<FrictionCompensator> friction)
    : SetpointFollower(static_cast<int>(KP.size()), hold_ticks, true, std::move(friction),
                       "motor pid"),
      KP_(KP),
      KI_(KI),
      KD_(KD),
      ff_(torque_feedforward) {
  const int n = static_cast<int>(KP.size());
  check_size(KI, n, "motor pid KI");
  check_size(KD, n, "motor pid KD");
  for (Vec* v : {&e_, &xi_, &fhat_, &thd_}) v->setZero(n);
}

void MotorPID::clear_state() {
  for (Vec* v : {&e_, &xi_, &fhat_, &thd_}) v->setZero();
}

void MotorPID::step(Bus& bus) {
  const int n = this->n();
  if (fric_) fric_->estimate(bus, fhat_);
  const fj_motor_pid base{0.0, 0.0, 0.0, Ts_, ff_ ? 1 : 0};
  for (int i = 0; i < n; ++i) {
    fj_setpoint sp;
    sp_.get(bus, i, Ts_, sp.th, sp.dth, sp.ddth, sp.td, sp.dtd);
    fj_motor_pid p = base;
    p.KP = KP_[i];
    p.KI = KI_[i];
    p.KD = KD_[i];
    bus.u[i] = fj_motor_pid_step(&p, &xi_[i], &sp, bus.y.theta[i], bus.y.dtheta[i], fric_ ? 1 : 0,
                                 fhat_[i], &e_[i]);
    thd_[i] = sp.th;
  }
  if (fric_) fric_->applied(bus, bus.u);
  ++sp_.tick;
}

}  // namespace flexjoint
