#include "flexjoint/dfilter.hpp"

#include <Eigen/LU>
#include <stdexcept>
#include <string>

#include "flexjoint/checks.hpp"

namespace flexjoint {

DiscreteSS::DiscreteSS(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                       const Eigen::RowVectorXd& C, double D)
    : A_(A), B_(B), C_(C), D_(D) {
  const auto n = A.rows();
  if (A.cols() != n)
    throw std::invalid_argument("filter: A is " + std::to_string(n) + " x " +
                                std::to_string(A.cols()) + ", expected a square matrix");
  check_length("filter: B", B.size(), n, "the order of A");
  check_length("filter: C", C.size(), n, "the order of A");
  x_ = Eigen::VectorXd::Zero(n);
  tmp_ = Eigen::VectorXd::Zero(n);
}

DiscreteSS DiscreteSS::gain(double D) {
  return DiscreteSS(Eigen::MatrixXd(0, 0), Eigen::VectorXd(0), Eigen::RowVectorXd(0), D);
}

double DiscreteSS::step(double u) {
  const fj_dss f = kernel();
  return fj_dss_step(&f, x_.data(), tmp_.data(), u);
}

void DiscreteSS::reset_to_steady(double u) {
  if (x_.size() == 0) return;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(x_.size(), x_.size());
  x_ = (I - A_).fullPivLu().solve(B_ * u);
}

double DiscreteSS::dc_gain() const {
  if (x_.size() == 0) return D_;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(x_.size(), x_.size());
  return C_.dot((I - A_).fullPivLu().solve(B_)) + D_;
}

}  // namespace flexjoint
