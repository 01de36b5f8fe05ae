// Discrete-time linear filter in state-space form, designed in Python (flexjoint.design)
// and executed here:  x[k+1] = A x[k] + B u[k],  y[k] = C x[k] + D u[k]  (SISO).
// The arithmetic is the C99 kernel cpp/kernels/fj_dss.h (shared with the generated C);
// this class owns the matrices and the state.
#pragma once
#include <Eigen/Core>

#include "fj_dss.h"

namespace flexjoint {

class DiscreteSS {
 public:
  DiscreteSS() = default;
  DiscreteSS(const Eigen::MatrixXd& A, const Eigen::VectorXd& B, const Eigen::RowVectorXd& C,
             double D);
  // A static gain y = D u.
  static DiscreteSS gain(double D);
  int order() const { return static_cast<int>(x_.size()); }
  void reset() { x_.setZero(); }
  // Sets the state to the steady state of a constant input u (requires I - A invertible).
  void reset_to_steady(double u);
  // Output for input u without advancing the state (direct feedthrough included).
  double output(double u) const {
    const fj_dss f = kernel();
    return fj_dss_output(&f, x_.data(), u);
  }
  // y[k] = C x[k] + D u[k]; then x[k+1] = A x[k] + B u[k].  Allocation free.
  double step(double u);
  const Eigen::VectorXd& state() const { return x_; }
  double dc_gain() const;
  // The kernel's view of the parameters (valid while this filter lives).
  fj_dss kernel() const { return fj_dss{order(), A_.data(), B_.data(), C_.data(), D_}; }
  // The state and the scratch array the kernel steps (order() values each).
  double* state_data() { return x_.data(); }
  double* scratch_data() { return tmp_.data(); }

 private:
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> A_;  // the kernel's layout
  Eigen::VectorXd B_, x_, tmp_;
  Eigen::RowVectorXd C_;
  double D_ = 0.0;
};

}  // namespace flexjoint
