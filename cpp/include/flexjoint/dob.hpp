// Disturbance observers (DOB) around a controller block, as engine blocks:
//
//   MotorDOB    Kim & Chung (IROS 2014), motor-side dynamics reshaping: nominal motor
//               B_n ddtheta_n + D_n dtheta_n + tau_s = tau_c + tau_k,
//               tau_m = tau_c + tau_k + tau_a,  tau_a = C(z) e_n,  e_n = theta_n - theta
//               (Fig. 3; eqs. 6-8 for tau_k)
//   ClassicDOB  Lee & Jung (one-wheel robot): d_hat = (P_n^-1 Q)(z) y - Q(z) u,
//               u = v - d_hat                                               (Fig. 7)
//
// Both hold the wrapped block and run it at their own tick; its logged signals are
// appended to theirs as "<inner kind>.<name>".  Nothing in step() allocates.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "fj_classic_dob.h"
#include "fj_classic_dob_sos.h"
#include "fj_motor_dob.h"
#include "flexjoint/block.hpp"
#include "flexjoint/dfilter.hpp"

namespace flexjoint {

// Kim & Chung's motor-side DOB (Fig. 3) around any motor-level controller.
//
// Per tick k (all signals sampled at t_k):
//   1. the wrapped controller runs on (theta_n, dtheta_n) [estimated feedback] or on the
//      measured (theta, dtheta) [measured feedback] and gives tau_c;
//   2. e_n = theta_n - theta,  tau_a = C0(z) e_n + c1 (dtheta_n - dtheta)
//      (C(s) = c1 s + C0(s): an improper PD/PID part uses the velocity difference,
//      the proper rest C0 runs as a discrete state-space filter);
//   3. tau_k (optional, eqs. 6-8): p = (dtheta_n - dtheta) tau_s; if p < 0 and
//      |dtheta_n| >= eps: tau_k = p / dtheta_n, else 0 (eps <= 0 disables it);
//   4. u = tau_c + tau_k + tau_a;
//   5. the nominal model B_n ddtheta_n + D_n dtheta_n = tau_c + tau_k - tau_s[k] is
//      advanced to t_{k+1} by its exact zero-order-hold discretisation.
// The nominal state starts at the measured (theta, dtheta) of the first tick.
// Steps 2-5 are the C99 kernel cpp/kernels/fj_motor_dob.h (the generated C runs it too);
// this block holds the wrapped controller, the bus and the log.
class MotorDOB : public WrapperBlock {
 public:
  MotorDOB(std::shared_ptr<Block> inner, const Vec& Bn, const Vec& Dn, std::vector<DiscreteSS> C0,
           const Vec& c1, bool estimated_feedback, const Vec& passivity_eps);
  std::string kind() const override { return "motor_dob"; }
  int n() const override { return static_cast<int>(Bn_.size()); }
  void configure(double Ts) override;
  void reset(const Bus& bus) override;
  void step(Bus& bus) override;
  // Values of the last tick (theta_n at that tick, so that e_n = theta_n - theta).
  void visit_log(LogVisitor& v) const override {
    v.signal("theta_n", th_nk_);
    v.signal("dtheta_n", dth_nk_);
    v.signal("e_n", e_n_);
    v.signal("tau_a", tau_a_);
    v.signal("tau_c", tau_c_);
    v.signal("tau_k", tau_k_);
    v.wrapped(*wrapped_);
  }
  bool estimated_feedback() const { return estimated_; }
  const std::shared_ptr<Block>& inner() const { return wrapped_; }
  // Nominal-model state (for tests and real-time use).
  const Vec& theta_n() const { return th_n_; }
  const Vec& dtheta_n() const { return dth_n_; }
  // The kernel's parameters of joint i (after configure).
  const fj_motor_dob& kernel(int i) const { return k_[static_cast<size_t>(i)]; }

 private:
  Vec Bn_, Dn_, c1_, eps_;
  std::vector<DiscreteSS> C0_;
  bool estimated_;
  bool started_ = false;
  // the kernel's parameters per joint (exact ZOH coefficients of  B_n s^2 + D_n s)
  std::vector<fj_motor_dob> k_;
  // state (the nominal motor, also handed to the wrapped block) and logged signals
  Vec th_n_, dth_n_, e_n_, tau_a_, tau_c_, tau_k_;
  Vec th_nk_, dth_nk_;  // nominal state at the last tick (logged)
  // measured angles saved while the wrapped block sees the nominal ones
  Vec th_meas_, dth_meas_;
};

// Classic DOB (Lee & Jung) around any outer controller v = outer(bus):
//   d_hat[k] = (P_n^-1 Q)(z) y[k] - Q(z) u[k],  u[k] = v[k] - d_hat[k]
// y = link angle q (link encoder) or motor angle theta.  The algebraic loop through the
// direct feedthrough D_q of Q(z) is solved exactly:
//   u[k] = (v[k] - (P_n^-1 Q)(z) y[k] + C_q x_q[k]) / (1 - D_q)
// so no artificial delay is added; with a strictly proper Q(z) (e.g. ZOH) Q acts on
// u[k-1], u[k-2], ... only.  The arithmetic is the C99 kernel cpp/kernels/fj_classic_dob.h.
class ClassicDOB : public WrapperBlock {
 public:
  ClassicDOB(std::shared_ptr<Block> outer, std::vector<DiscreteSS> pn_inv_q,
             std::vector<DiscreteSS> q, bool measure_link);
  // The same law with both filters as cascades of second-order sections (the kernel
  // cpp/kernels/fj_classic_dob_sos.h): per joint, the rows {b0, b1, b2, a1, a2} of each
  // section in the delta operator (cpp/kernels/fj_sos.h), one after the other.
  static std::shared_ptr<ClassicDOB> sections(std::shared_ptr<Block> outer,
                                              std::vector<std::vector<double>> pn_inv_q,
                                              std::vector<std::vector<double>> q,
                                              bool measure_link);
  std::string kind() const override { return "classic_dob"; }
  int n() const override { return static_cast<int>(d_hat_.size()); }
  void reset(const Bus& bus) override;
  void step(Bus& bus) override;
  void visit_log(LogVisitor& v) const override {
    v.signal("d_hat", d_hat_);
    v.signal("v", v_);
    v.signal("y", y_);
    v.wrapped(*wrapped_);
  }
  const std::shared_ptr<Block>& outer() const { return wrapped_; }
  // "ss" (the balanced state space, fj_classic_dob.h) or "sos" (fj_classic_dob_sos.h)
  std::string realization() const { return sos_ ? "sos" : "ss"; }

 private:
  struct SosTag {};
  ClassicDOB(SosTag, std::shared_ptr<Block> outer, std::vector<std::vector<double>> pn_inv_q,
             std::vector<std::vector<double>> q, bool measure_link);
  std::vector<DiscreteSS> pnq_, q_;
  // realization "sos": the sections per joint and their states (2 per section)
  bool sos_ = false;
  std::vector<std::vector<double>> pnq_c_, q_c_, pnq_s_, q_s_;
  Vec dq_;  // direct feedthrough of each Q(z)
  bool link_;
  Vec d_hat_, v_, y_;
  Vec tmp_;  // the kernel's scratch (the largest filter order)
};

}  // namespace flexjoint
