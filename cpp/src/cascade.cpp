// Le-Tien & Albu-Schaeffer cascade: outer computed-torque loop, inner state feedback with
// position integrators (see cascade.hpp for the laws).
#include "flexjoint/cascade.hpp"

#include "fj_cascade_inner.h"

#include <cmath>
#include <stdexcept>

#include "flexjoint/checks.hpp"

namespace flexjoint {

// ---- outer loop -----------------------------------------------------------------------

CascadeOuter::CascadeOuter(std::unique_ptr<LinkModel> model, const Vec& K, const Vec& Kq,
                           const Vec& Lambda, CascadeOuterOptions opt)
    : model_(std::move(model)), K_(K), Kq_(Kq), Lam_(Lambda), opt_(opt) {
  if (!model_) throw std::invalid_argument("cascade outer: no rigid-body model");
  const int n = static_cast<int>(K.size());
  if (model_->nq() != n)
    throw std::invalid_argument("cascade outer: model has " + std::to_string(model_->nq()) +
                                " joints, K has " + std::to_string(n));
  check_size(Kq, n, "cascade outer Kq");
  check_size(Lambda, n, "cascade outer Lambda");
  for (int i = 0; i < n; ++i)
    if (!(K[i] > 0.0)) throw std::invalid_argument("cascade outer: K must be positive");
  for (Vec* v : {&qh_, &dqh_,    &eq_,  &deq_, &v_,    &acc_,   &tau_,       &tau_prev_,
                 &d_,  &d_prev_, &dd_,  &thd_, &ddqh_, &dddqd_, &ddqd_prev_, &f1_,
                 &f2_, &qp_,     &dqp_, &qdp_, &dqdp_, &ddqdp_})
    v->setZero(n);
}

void CascadeOuter::configure(double Ts) {
  Block::configure(Ts);
  a_ = opt_.diff_cutoff_hz > 0.0 ? std::exp(-2.0 * M_PI * opt_.diff_cutoff_hz * Ts) : 0.0;
  // central-difference step of the model-based derivative: truncation (w eps)^2 / 6
  // (2e-3 relative at 150 Hz), round-off ~ 1e-16 |tau_d| / eps (negligible)
  eps_ = 0.1 * Ts;
}

void CascadeOuter::reset(const Bus&) {
  for (Vec* v :
       {&eq_, &deq_, &tau_, &tau_prev_, &d_, &d_prev_, &dd_, &thd_, &ddqh_, &dddqd_, &ddqd_prev_})
    v->setZero();
  started_ = false;
  // warm the model's workspace so that step() does not allocate
  qh_.setZero();
  dqh_.setZero();
  model_->computed_torque(qh_, dqh_, v_, acc_, true, tau_);
  model_->gravity(qh_, tau_);
  model_->forward_dynamics(qh_, dqh_, tau_, ddqh_);
  tau_.setZero();
  ddqh_.setZero();
}

void CascadeOuter::law(const Vec& q, const Vec& dq, const Vec& qd, const Vec& dqd, const Vec& ddqd,
                       Vec& out, Vec* eq, Vec* deq) {
  const int n = this->n();
  for (int i = 0; i < n; ++i) {
    const double e = qd[i] - q[i], de = dqd[i] - dq[i];
    v_[i] = dqd[i] + Lam_[i] * e;
    acc_[i] = ddqd[i] + Lam_[i] * de;
    if (eq) (*eq)[i] = e;
    if (deq) (*deq)[i] = de;
  }
  model_->computed_torque(q, dq, v_, acc_, true, out);
  for (int i = 0; i < n; ++i) out[i] += Kq_[i] * (dqd[i] - dq[i] + Lam_[i] * (qd[i] - q[i]));
}

// tau_d(t) = F(q(t), dq(t), q_d(t), dq_d(t), ddq_d(t)) (eq. 14).  Its time derivative along
// the motion needs the link acceleration: from the model and the joint-torque sensor,
//   ddq = M^-1 (tau_s - C dq - g)   (forward dynamics; unknown link-side loads ignored),
// and the reference jerk (backward difference of ddq_d, smooth by construction):
//   dtau_d = (F(x + eps dx) - F(x - eps dx)) / (2 eps),  dx = (dq, ddq, dq_d, ddq_d, dddq_d)
// (exact to O(eps^2): the directional derivative of the law, with the exact C and g terms).
// ddtau_d is the backward difference of this dtau_d over one outer tick, unfiltered: the
// mean of the exact second derivative over the last tick, i.e. half a tick of lag and a
// sinc roll-off that keeps the measured link jerk out of the J ddtheta_d feed-forward.
// No measured signal is differentiated and no filter is needed.
void CascadeOuter::model_derivatives(const Bus& bus) {
  const int n = this->n();
  const double h = eps_;
  model_->forward_dynamics(qh_, dqh_, bus.y.tau_s, ddqh_);
  for (int i = 0; i < n; ++i) {
    dddqd_[i] = started_ ? (bus.ddq_d[i] - ddqd_prev_[i]) / Ts_ : 0.0;
    ddqd_prev_[i] = bus.ddq_d[i];
  }
  for (int s = 0; s < 2; ++s) {
    const double sg = s == 0 ? h : -h;
    for (int i = 0; i < n; ++i) {
      qp_[i] = qh_[i] + sg * dqh_[i];
      dqp_[i] = dqh_[i] + sg * ddqh_[i];
      qdp_[i] = bus.q_d[i] + sg * bus.dq_d[i];
      dqdp_[i] = bus.dq_d[i] + sg * bus.ddq_d[i];
      ddqdp_[i] = bus.ddq_d[i] + sg * dddqd_[i];
    }
    law(qp_, dqp_, qdp_, dqdp_, ddqdp_, s == 0 ? f1_ : f2_, nullptr, nullptr);
  }
  for (int i = 0; i < n; ++i) {
    d_[i] = (f1_[i] - f2_[i]) / (2.0 * h);
    dd_[i] = started_ ? (d_[i] - d_prev_[i]) / Ts_ : 0.0;
    d_prev_[i] = d_[i];
  }
}

void CascadeOuter::step(Bus& bus) {
  const int n = this->n();
  const Measurement& y = bus.y;
  if (opt_.setpoint) {
    model_->gravity(bus.q_d, tau_);
    for (int i = 0; i < n; ++i) {
      eq_[i] = bus.q_d[i] - (opt_.link_from_torque ? y.theta[i] - y.tau_s[i] / K_[i] : y.q[i]);
      bus.tau_d[i] = tau_[i];
      bus.dtau_d[i] = 0.0;
      bus.theta_d[i] = thd_[i] = bus.q_d[i] + tau_[i] / K_[i];
      bus.dtheta_d[i] = 0.0;
      bus.ddtheta_d[i] = 0.0;
      d_[i] = dd_[i] = 0.0;
    }
    return;
  }
  for (int i = 0; i < n; ++i) {
    if (opt_.link_from_torque) {
      qh_[i] = y.theta[i] - y.tau_s[i] / K_[i];
      dqh_[i] = y.dtheta[i] - y.dtau_s[i] / K_[i];
    } else {
      qh_[i] = y.q[i];
      dqh_[i] = y.dq[i];
    }
  }
  law(qh_, dqh_, bus.q_d, bus.dq_d, bus.ddq_d, tau_, &eq_, &deq_);
  if (opt_.derivatives == TorqueDerivatives::Model) {
    model_derivatives(bus);
  } else {
    // filtered differentiator: d = lowpass((tau_k - tau_{k-1}) / Ts), dd likewise from d
    const double Ts = Ts_, a = a_;
    for (int i = 0; i < n; ++i) {
      if (!started_) {
        tau_prev_[i] = tau_[i];
        d_prev_[i] = 0.0;
      }
      const double d_raw = (tau_[i] - tau_prev_[i]) / Ts;
      d_[i] = a * d_[i] + (1.0 - a) * d_raw;
      const double dd_raw = started_ ? (d_[i] - d_prev_[i]) / Ts : 0.0;
      dd_[i] = a * dd_[i] + (1.0 - a) * dd_raw;
      tau_prev_[i] = tau_[i];
      d_prev_[i] = d_[i];
    }
  }
  for (int i = 0; i < n; ++i) {
    bus.write_motor_setpoint(i, K_[i], tau_[i], d_[i], dd_[i]);
    thd_[i] = bus.theta_d[i];
  }
  started_ = true;
}

// ---- inner state feedback -------------------------------------------------------------

CascadeInner::CascadeInner(const Vec& J, const Vec& KP, const Vec& KI, const Vec& KD, const Vec& KT,
                           const Vec& KS, StateFeedbackOptions opt,
                           std::shared_ptr<FrictionCompensator> friction)
    : SetpointFollower(static_cast<int>(J.size()), opt.hold_ticks, opt.extrapolate,
                       std::move(friction), "state feedback"),
      J_(J),
      KP_(KP),
      KI_(KI),
      KD_(KD),
      KT_(KT),
      KS_(KS),
      opt_(opt) {
  const int n = static_cast<int>(J.size());
  check_size(KP, n, "state feedback KP");
  check_size(KI, n, "state feedback KI");
  check_size(KD, n, "state feedback KD");
  check_size(KT, n, "state feedback KT");
  check_size(KS, n, "state feedback KS");
  for (Vec* v : {&e_, &et_, &xi_, &fhat_, &thd_, &td_}) v->setZero(n);
}

void CascadeInner::clear_state() {
  for (Vec* v : {&e_, &et_, &xi_, &fhat_, &thd_, &td_}) v->setZero();
}

void CascadeInner::step(Bus& bus) {
  const int n = this->n();
  const Measurement& y = bus.y;
  if (fric_) fric_->estimate(bus, fhat_);
  const fj_cascade_inner base{
      0.0, 0.0, 0.0, 0.0, 0.0, 0.0, Ts_, opt_.tracking ? 1 : 0, opt_.integrators ? 1 : 0};
  for (int i = 0; i < n; ++i) {
    fj_setpoint sp;
    sp_.get(bus, i, Ts_, sp.th, sp.dth, sp.ddth, sp.td, sp.dtd);
    fj_cascade_inner p = base;
    p.J = J_[i];
    p.KP = KP_[i];
    p.KI = KI_[i];
    p.KD = KD_[i];
    p.KT = KT_[i];
    p.KS = KS_[i];
    bus.u[i] = fj_cascade_inner_step(&p, &xi_[i], &sp, y.theta[i], y.dtheta[i], y.tau_s[i],
                                     y.dtau_s[i], fric_ ? 1 : 0, fhat_[i], &e_[i], &et_[i]);
    thd_[i] = sp.th;
    td_[i] = sp.td;
  }
  if (fric_) fric_->applied(bus, bus.u);
  ++sp_.tick;
}

}  // namespace flexjoint
