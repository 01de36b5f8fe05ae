// Disturbance observers: Kim & Chung's motor-side DOB and Lee & Jung's classic DOB (see
// dob.hpp for the equations).
#include "flexjoint/dob.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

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
  for (Vec* v : {&th_n_, &dth_n_, &e_n_, &tau_a_, &tau_c_, &tau_k_, &th_meas_, &dth_meas_, &th_nk_,
                 &dth_nk_})
    v->setZero(n);
  k_.assign(static_cast<size_t>(n), fj_motor_dob{});  // set by configure(Ts)
}

void MotorDOB::configure(double Ts) {
  WrapperBlock::configure(Ts);
  for (int i = 0; i < Bn_.size(); ++i)
    fj_motor_dob_configure(&k_[static_cast<size_t>(i)], Bn_[i], Dn_[i], c1_[i], eps_[i], Ts);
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
    for (int i = 0; i < n; ++i) {
      fj_motor_dob_state s;
      fj_motor_dob_start(&s, bus.y.theta[i], bus.y.dtheta[i]);
      th_n_[i] = s.th_n;
      dth_n_[i] = s.dth_n;
    }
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
    tau_c_[i] = bus.u[i];
    th_nk_[i] = th_n_[i];
    dth_nk_[i] = dth_n_[i];
    DiscreteSS& C0 = C0_[static_cast<size_t>(i)];
    const fj_dss c0 = C0.kernel();
    fj_motor_dob_state s{th_n_[i], dth_n_[i]};
    fj_motor_dob_out o;
    fj_motor_dob_step(&k_[static_cast<size_t>(i)], &c0, C0.state_data(), C0.scratch_data(), &s,
                      bus.y.theta[i], bus.y.dtheta[i], bus.y.tau_s[i], tau_c_[i], &o);
    th_n_[i] = s.th_n;
    dth_n_[i] = s.dth_n;
    e_n_[i] = o.e_n;
    tau_a_[i] = o.tau_a;
    tau_k_[i] = o.tau_k;
    bus.u[i] = o.u;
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
  int m = 1;  // the kernel's scratch: the largest filter order
  for (int i = 0; i < n; ++i)
    m = std::max({m, pnq_[static_cast<size_t>(i)].order(), q_[static_cast<size_t>(i)].order()});
  tmp_.setZero(m);
}

namespace {
// The rows of one cascade (delta form, fj_sos.h): a positive multiple of 5 finite numbers.
void check_sections(const std::vector<double>& c, const char* what) {
  if (c.empty() || c.size() % 5 != 0)
    throw std::invalid_argument(std::string("classic_dob.") + what + ": got " +
                                std::to_string(c.size()) +
                                " coefficients, expected rows of 5 (b0, b1, b2, a1, a2)");
  for (double x : c)
    if (!std::isfinite(x))
      throw std::invalid_argument(std::string("classic_dob.") + what + ": got " +
                                  std::to_string(x) + ", expected finite coefficients");
}
}  // namespace

std::shared_ptr<ClassicDOB> ClassicDOB::sections(std::shared_ptr<Block> outer,
                                                 std::vector<std::vector<double>> pn_inv_q,
                                                 std::vector<std::vector<double>> q,
                                                 bool measure_link) {
  return std::shared_ptr<ClassicDOB>(
      new ClassicDOB(SosTag{}, std::move(outer), std::move(pn_inv_q), std::move(q), measure_link));
}

ClassicDOB::ClassicDOB(SosTag, std::shared_ptr<Block> outer,
                       std::vector<std::vector<double>> pn_inv_q,
                       std::vector<std::vector<double>> q, bool measure_link)
    : WrapperBlock(
          check_wrapped(std::move(outer), static_cast<int>(pn_inv_q.size()), "classic_dob")),
      sos_(true),
      pnq_c_(std::move(pn_inv_q)),
      q_c_(std::move(q)),
      link_(measure_link) {
  const auto n = pnq_c_.size();
  if (q_c_.size() != n) throw std::invalid_argument("classic_dob.Q: expected one filter per joint");
  dq_.setZero(static_cast<Eigen::Index>(n));
  for (size_t i = 0; i < n; ++i) {
    check_sections(pnq_c_[i], "pn_inv_q");
    check_sections(q_c_[i], "Q");
    const fj_sos f{static_cast<int>(q_c_[i].size() / 5), q_c_[i].data()};
    dq_[static_cast<Eigen::Index>(i)] = fj_sos_feedthrough(&f);
    if (std::fabs(1.0 - dq_[static_cast<Eigen::Index>(i)]) < 1e-9)
      throw std::invalid_argument("classic_dob.Q: direct feedthrough D = 1 (ill-posed loop)");
    pnq_s_.emplace_back(2 * (pnq_c_[i].size() / 5), 0.0);
    q_s_.emplace_back(2 * (q_c_[i].size() / 5), 0.0);
  }
  d_hat_.setZero(static_cast<Eigen::Index>(n));
  v_.setZero(static_cast<Eigen::Index>(n));
  y_.setZero(static_cast<Eigen::Index>(n));
  tmp_.setZero(1);
}

void ClassicDOB::reset(const Bus& bus) {
  wrapped_->reset(bus);
  for (auto& f : pnq_) f.reset();
  for (auto& f : q_) f.reset();
  for (auto& s : pnq_s_) std::fill(s.begin(), s.end(), 0.0);
  for (auto& s : q_s_) std::fill(s.begin(), s.end(), 0.0);
  d_hat_.setZero();
  v_.setZero();
  y_.setZero();
}

void ClassicDOB::step(Bus& bus) {
  wrapped_->step(bus);
  for (int i = 0; i < n(); ++i) {
    const auto k = static_cast<size_t>(i);
    v_[i] = bus.u[i];
    y_[i] = link_ ? bus.y.q[i] : bus.y.theta[i];
    if (sos_) {
      const fj_classic_dob_sos p{{static_cast<int>(pnq_c_[k].size() / 5), pnq_c_[k].data()},
                                 {static_cast<int>(q_c_[k].size() / 5), q_c_[k].data()}};
      double d_hat = 0.0;
      bus.u[i] =
          fj_classic_dob_sos_step(&p, pnq_s_[k].data(), q_s_[k].data(), v_[i], y_[i], &d_hat);
      d_hat_[i] = d_hat;
      continue;
    }
    const fj_classic_dob p{pnq_[k].kernel(), q_[k].kernel()};
    double d_hat = 0.0;
    bus.u[i] = fj_classic_dob_step(&p, pnq_[k].state_data(), q_[k].state_data(), tmp_.data(), v_[i],
                                   y_[i], &d_hat);
    d_hat_[i] = d_hat;
  }
}

}  // namespace flexjoint
