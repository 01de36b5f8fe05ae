// Disturbance observers: Kim & Chung's motor-side DOB and Lee & Jung's classic DOB (see
// dob.hpp for the equations).
#include "flexjoint/dob.hpp"

#include <cmath>
#include <stdexcept>

#include "flexjoint/checks.hpp"

namespace flexjoint {

// ---- motor-side DOB -------------------------------------------------------------------

MotorDOB::MotorDOB(std::shared_ptr<Block> inner, const Vec& Bn, const Vec& Dn,
                   std::vector<DiscreteSS> C0, const Vec& c1, bool estimated_feedback,
                   const Vec& passivity_eps)
    : WrapperBlock(check_wrapped(std::move(inner), static_cast<int>(Bn.size()), "motor_dob")),
      Bn_(Bn),
      Dn_(Dn),
      c1_(c1),
      eps_(passivity_eps),
      C0_(std::move(C0)),
      estimated_(estimated_feedback) {
  const int n = static_cast<int>(Bn.size());
  check_size(Dn, n, "motor_dob.Dn");
  check_size(c1, n, "motor_dob.c1");
  check_size(passivity_eps, n, "motor_dob.passivity_eps");
  if (static_cast<int>(C0_.size()) != n)
    throw std::invalid_argument("motor_dob.C: expected one filter per joint");
  for (int i = 0; i < n; ++i) {
    if (!(Bn[i] > 0)) throw std::invalid_argument("motor_dob.Bn: must be positive");
    if (!(Dn[i] >= 0)) throw std::invalid_argument("motor_dob.Dn: must be non-negative");
  }
  for (Vec* v : {&phi_, &psi_, &gw_, &gth_, &th_n_, &dth_n_, &e_n_, &tau_a_, &tau_c_, &tau_k_,
                 &th_meas_, &dth_meas_, &th_nk_, &dth_nk_})
    v->setZero(n);
}

void MotorDOB::configure(double Ts) {
  WrapperBlock::configure(Ts);
  // Exact ZOH discretisation of  B dw/dt = -D w + u,  dth/dt = w  over Ts:
  //   w+  = phi w + gw u,   th+ = th + psi w + gth u,   a = D/B,
  //   phi = e^{-a Ts}, psi = (1 - phi)/a, gw = psi/B, gth = (Ts - psi)/(a B).
  for (int i = 0; i < Bn_.size(); ++i) {
    const double B = Bn_[i], a = Dn_[i] / Bn_[i], x = a * Ts;
    if (x < 1e-6) {  // series (D_n -> 0: double integrator)
      psi_[i] = Ts * (1.0 - x / 2.0 + x * x / 6.0);
      gth_[i] = Ts * Ts * (0.5 - x / 6.0 + x * x / 24.0) / B;
      phi_[i] = 1.0 - x + x * x / 2.0;
    } else {
      const double one_minus_phi = -std::expm1(-x);
      phi_[i] = 1.0 - one_minus_phi;
      psi_[i] = one_minus_phi / a;
      gth_[i] = (Ts - psi_[i]) / (a * B);
    }
    gw_[i] = psi_[i] / B;
  }
}

void MotorDOB::reset(const Bus& bus) {
  wrapped_->reset(bus);
  for (auto& f : C0_) f.reset();
  for (Vec* v : {&th_n_, &dth_n_, &e_n_, &tau_a_, &tau_c_, &tau_k_, &th_nk_, &dth_nk_})
    v->setZero();
  started_ = false;
}

void MotorDOB::step(Bus& bus) {
  const int n = this->n();
  if (!started_) {  // the nominal motor starts where the real one is
    th_n_ = bus.y.theta;
    dth_n_ = bus.y.dtheta;
    started_ = true;
  }
  if (estimated_) {
    th_meas_ = bus.y.theta;
    dth_meas_ = bus.y.dtheta;
    bus.y.theta = th_n_;
    bus.y.dtheta = dth_n_;
    wrapped_->step(bus);
    bus.y.theta = th_meas_;
    bus.y.dtheta = dth_meas_;
  } else {
    wrapped_->step(bus);
  }
  for (int i = 0; i < n; ++i) {
    const double th = bus.y.theta[i], dth = bus.y.dtheta[i], ts = bus.y.tau_s[i];
    tau_c_[i] = bus.u[i];
    th_nk_[i] = th_n_[i];
    dth_nk_[i] = dth_n_[i];
    e_n_[i] = th_n_[i] - th;
    const double de = dth_n_[i] - dth;
    tau_a_[i] = C0_[i].step(e_n_[i]) + c1_[i] * de;
    double tk = 0.0;
    if (eps_[i] > 0.0) {
      const double p = de * ts;
      if (p < 0.0 && std::fabs(dth_n_[i]) >= eps_[i]) tk = p / dth_n_[i];
    }
    tau_k_[i] = tk;
    bus.u[i] = tau_c_[i] + tk + tau_a_[i];
    // nominal motor, input held over the tick
    const double w = tau_c_[i] + tk - ts;
    const double v = dth_n_[i];
    th_n_[i] += psi_[i] * v + gth_[i] * w;
    dth_n_[i] = phi_[i] * v + gw_[i] * w;
  }
}

// ---- classic DOB ----------------------------------------------------------------------

ClassicDOB::ClassicDOB(std::shared_ptr<Block> outer, std::vector<DiscreteSS> pn_inv_q,
                       std::vector<DiscreteSS> q, bool measure_link)
    : WrapperBlock(
          check_wrapped(std::move(outer), static_cast<int>(pn_inv_q.size()), "classic_dob")),
      pnq_(std::move(pn_inv_q)),
      q_(std::move(q)),
      link_(measure_link) {
  const int n = static_cast<int>(pnq_.size());
  if (static_cast<int>(q_.size()) != n)
    throw std::invalid_argument("classic_dob.Q: expected one filter per joint");
  dq_.setZero(n);
  for (int i = 0; i < n; ++i) {
    q_[i].reset();
    dq_[i] = q_[i].output(1.0) - q_[i].output(0.0);  // direct feedthrough D of Q(z)
    if (std::fabs(1.0 - dq_[i]) < 1e-9)
      throw std::invalid_argument("classic_dob.Q: direct feedthrough D = 1 (ill-posed loop)");
  }
  d_hat_.setZero(n);
  v_.setZero(n);
  y_.setZero(n);
}

void ClassicDOB::reset(const Bus& bus) {
  wrapped_->reset(bus);
  for (auto& f : pnq_) f.reset();
  for (auto& f : q_) f.reset();
  d_hat_.setZero();
  v_.setZero();
  y_.setZero();
}

void ClassicDOB::step(Bus& bus) {
  wrapped_->step(bus);
  for (int i = 0; i < n(); ++i) {
    v_[i] = bus.u[i];
    y_[i] = link_ ? bus.y.q[i] : bus.y.theta[i];
    const double py = pnq_[i].step(y_[i]);
    const double qx = q_[i].output(0.0);  // C_q x_q[k]
    const double u = (v_[i] - py + qx) / (1.0 - dq_[i]);
    d_hat_[i] = py - (qx + dq_[i] * u);
    q_[i].step(u);
    bus.u[i] = u;
  }
}

}  // namespace flexjoint
