// Closed-form link models: independent inertias, the inverted stick, the planar 2-link arm.
#include <cmath>
#include <stdexcept>
#include <string>

#include "flexjoint/checks.hpp"
#include "flexjoint/link_model.hpp"

namespace flexjoint {

void LinkModel::computed_torque(const Vec& q, const Vec& dq, const Vec& v, const Vec& a,
                                bool with_gravity, Vec& tau) {
  const int n = nq();
  if (ct_M_.rows() != n) {
    ct_M_.resize(n, n);
    ct_C_.resize(n, n);
    ct_g_.resize(n);
  }
  mass_matrix(q, ct_M_);
  coriolis_matrix(q, dq, ct_C_);
  tau.noalias() = ct_M_ * a;
  tau.noalias() += ct_C_ * v;
  if (with_gravity) {
    gravity(q, ct_g_);
    tau += ct_g_;
  }
}

namespace {

class InertiaLink final : public LinkModel {
 public:
  explicit InertiaLink(const Vec& J) : J_(J) {
    for (int i = 0; i < J.size(); ++i)
      check_positive("link inertia J[" + std::to_string(i) + "]", J[i], "kg m^2");
    inv_J_ = J_.cwiseInverse();  // multiplication instead of division per call
  }
  int nq() const override { return static_cast<int>(J_.size()); }
  std::string name() const override { return "inertia"; }
  void forward_dynamics(const Vec&, const Vec&, const Vec& tau, Vec& ddq) override {
    const Eigen::Index n = inv_J_.size();
    if (ddq.size() != n) ddq.resize(n);
    const double* t = tau.data();
    const double* w = inv_J_.data();
    double* a = ddq.data();
    for (Eigen::Index i = 0; i < n; ++i) a[i] = t[i] * w[i];
  }
  void inverse_dynamics(const Vec&, const Vec&, const Vec& ddq, Vec& tau) override {
    tau = J_.cwiseProduct(ddq);
  }
  void gravity(const Vec&, Vec& g) override { g.setZero(J_.size()); }
  void mass_matrix(const Vec&, Mat& M) override { M = J_.asDiagonal(); }
  void coriolis_matrix(const Vec&, const Vec&, Mat& C) override { C.setZero(J_.size(), J_.size()); }
  double potential_energy(const Vec&) override { return 0.0; }
  std::unique_ptr<LinkModel> clone() const override { return std::make_unique<InertiaLink>(*this); }
  const Vec* decoupled_inverse_inertia() const override { return &inv_J_; }

 private:
  Vec J_, inv_J_;
};

class InvertedStick final : public LinkModel {
 public:
  InvertedStick(double I, double mgl) : I_(I), mgl_(mgl) {
    check_positive("stick inertia", I, "kg m^2");
    check_finite("stick m g l", mgl, "Nm");
  }
  int nq() const override { return 1; }
  std::string name() const override { return "inverted_stick"; }
  void forward_dynamics(const Vec& q, const Vec&, const Vec& tau, Vec& ddq) override {
    ddq[0] = (tau[0] + mgl_ * std::sin(q[0])) / I_;
  }
  void inverse_dynamics(const Vec& q, const Vec&, const Vec& ddq, Vec& tau) override {
    tau[0] = I_ * ddq[0] - mgl_ * std::sin(q[0]);
  }
  void gravity(const Vec& q, Vec& g) override { g[0] = -mgl_ * std::sin(q[0]); }
  void mass_matrix(const Vec&, Mat& M) override {
    M.resize(1, 1);
    M(0, 0) = I_;
  }
  void coriolis_matrix(const Vec&, const Vec&, Mat& C) override { C.setZero(1, 1); }
  double potential_energy(const Vec& q) override { return mgl_ * std::cos(q[0]); }
  std::unique_ptr<LinkModel> clone() const override {
    return std::make_unique<InvertedStick>(*this);
  }

 private:
  double I_, mgl_;
};

class Planar2 final : public LinkModel {
 public:
  Planar2(double m1, double m2, double l1, double l2, double lc1, double lc2, double I1, double I2,
          double g)
      : m1_(m1), m2_(m2), l1_(l1), l2_(l2), lc1_(lc1), lc2_(lc2), I1_(I1), I2_(I2), g_(g) {
    const char* names[] = {"m1", "m2", "l1", "l2", "lc1", "lc2", "I1", "I2"};
    const double values[] = {m1, m2, l1, l2, lc1, lc2, I1, I2};
    for (int k = 0; k < 8; ++k)
      check_nonnegative(std::string("planar2 ") + names[k], values[k],
                        k < 2   ? "kg"
                        : k < 6 ? "m"
                                : "kg m^2");
    check_finite("planar2 g", g, "m/s^2");
  }
  int nq() const override { return 2; }
  std::string name() const override { return "planar2"; }
  void mass(double q2, double& M11, double& M12, double& M22) const {
    const double c2 = std::cos(q2);
    M11 = I1_ + I2_ + m1_ * lc1_ * lc1_ + m2_ * (l1_ * l1_ + lc2_ * lc2_ + 2 * l1_ * lc2_ * c2);
    M12 = I2_ + m2_ * (lc2_ * lc2_ + l1_ * lc2_ * c2);
    M22 = I2_ + m2_ * lc2_ * lc2_;
  }
  void bias(const Vec& q, const Vec& dq, double& b1, double& b2) const {
    const double h = -m2_ * l1_ * lc2_ * std::sin(q[1]);
    const double c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    const double g1 = (m1_ * lc1_ + m2_ * l1_) * g_ * c1 + m2_ * lc2_ * g_ * c12;
    const double g2 = m2_ * lc2_ * g_ * c12;
    b1 = h * dq[1] * dq[0] + h * (dq[0] + dq[1]) * dq[1] + g1;
    b2 = -h * dq[0] * dq[0] + g2;
  }
  void forward_dynamics(const Vec& q, const Vec& dq, const Vec& tau, Vec& ddq) override {
    double M11, M12, M22, b1, b2;
    mass(q[1], M11, M12, M22);
    bias(q, dq, b1, b2);
    const double r1 = tau[0] - b1, r2 = tau[1] - b2;
    const double det = M11 * M22 - M12 * M12;
    ddq[0] = (M22 * r1 - M12 * r2) / det;
    ddq[1] = (M11 * r2 - M12 * r1) / det;
  }
  void inverse_dynamics(const Vec& q, const Vec& dq, const Vec& ddq, Vec& tau) override {
    double M11, M12, M22, b1, b2;
    mass(q[1], M11, M12, M22);
    bias(q, dq, b1, b2);
    tau[0] = M11 * ddq[0] + M12 * ddq[1] + b1;
    tau[1] = M12 * ddq[0] + M22 * ddq[1] + b2;
  }
  void gravity(const Vec& q, Vec& g) override {
    const double c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    g[0] = (m1_ * lc1_ + m2_ * l1_) * g_ * c1 + m2_ * lc2_ * g_ * c12;
    g[1] = m2_ * lc2_ * g_ * c12;
  }
  void mass_matrix(const Vec& q, Mat& M) override {
    M.resize(2, 2);
    mass(q[1], M(0, 0), M(0, 1), M(1, 1));
    M(1, 0) = M(0, 1);
  }
  void coriolis_matrix(const Vec& q, const Vec& dq, Mat& C) override {
    const double h = -m2_ * l1_ * lc2_ * std::sin(q[1]);
    C.resize(2, 2);
    C(0, 0) = h * dq[1];
    C(0, 1) = h * (dq[0] + dq[1]);
    C(1, 0) = -h * dq[0];
    C(1, 1) = 0.0;
  }
  double potential_energy(const Vec& q) override {
    return (m1_ * lc1_ + m2_ * l1_) * g_ * std::sin(q[0]) + m2_ * lc2_ * g_ * std::sin(q[0] + q[1]);
  }
  std::unique_ptr<LinkModel> clone() const override { return std::make_unique<Planar2>(*this); }

 private:
  double m1_, m2_, l1_, l2_, lc1_, lc2_, I1_, I2_, g_;
};

}  // namespace

std::unique_ptr<LinkModel> make_inertia_link(const Vec& J) {
  if (J.size() == 0)
    throw std::invalid_argument("make_inertia_link: J has no values, expected one per joint");
  return std::make_unique<InertiaLink>(J);
}
std::unique_ptr<LinkModel> make_inverted_stick(double inertia, double mgl) {
  return std::make_unique<InvertedStick>(inertia, mgl);
}
std::unique_ptr<LinkModel> make_planar2(double m1, double m2, double l1, double l2, double lc1,
                                        double lc2, double I1, double I2, double g) {
  return std::make_unique<Planar2>(m1, m2, l1, l2, lc1, lc2, I1, I2, g);
}

}  // namespace flexjoint
