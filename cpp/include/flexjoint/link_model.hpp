// Link-side rigid-body dynamics  M(q) ddq + C(q,dq) dq + g(q) = tau.
// One abstract interface; closed-form benchmark robots and URDF robots (Pinocchio,
// compiled in a single translation unit) implement it.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace flexjoint {

class RevoluteTree;

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

// A LinkModel instance owns its parameters *and* its scratch workspace, so every
// simulation and every model-based controller holds its own instance (clone()).
class LinkModel {
 public:
  virtual ~LinkModel() = default;
  virtual int nq() const = 0;
  virtual std::string name() const = 0;
  // ddq = M(q)^-1 (tau - C(q,dq) dq - g(q))
  virtual void forward_dynamics(const Vec& q, const Vec& dq, const Vec& tau, Vec& ddq) = 0;
  // tau = M(q) ddq + C(q,dq) dq + g(q)
  virtual void inverse_dynamics(const Vec& q, const Vec& dq, const Vec& ddq, Vec& tau) = 0;
  virtual void gravity(const Vec& q, Vec& g) = 0;
  virtual void mass_matrix(const Vec& q, Mat& M) = 0;
  // Coriolis/centrifugal matrix C(q, dq) with  C(q,dq) dq = Coriolis torques, and
  // dM/dt - 2C skew-symmetric.
  virtual void coriolis_matrix(const Vec& q, const Vec& dq, Mat& C) = 0;
  // Computed-torque form  tau = M(q) a + C(q,dq) v (+ g(q)); used by the cascaded outer
  // loop with reference velocity v and acceleration a.  Allocates nothing once the
  // workspace has been used once.  The default forms M and C; a model with a recursive
  // algorithm for it overrides.
  virtual void computed_torque(const Vec& q, const Vec& dq, const Vec& v, const Vec& a,
                               bool with_gravity, Vec& tau);
  virtual std::unique_ptr<LinkModel> clone() const = 0;
  // For links whose joints are independent constant inertias without gravity or
  // Coriolis terms (forward dynamics ddq_i = tau_i * inv_J_i, whatever q and dq): the n
  // values inv_J_i that forward_dynamics multiplies by; nullptr otherwise.  The plant then
  // integrates joint by joint without calling forward_dynamics (the same products), and
  // the batched engine (batch.hpp) steps such plants across runs in SIMD lanes.
  virtual const Vec* decoupled_inverse_inertia() const { return nullptr; }
  // The RevoluteTree that forward_dynamics runs on, nullptr for any other dynamics: the
  // batched engine steps plants of such links across runs in SIMD lanes (batch.hpp).
  virtual const RevoluteTree* revolute_tree() const { return nullptr; }
  // Potential energy of gravity (for energy checks); kinetic energy is 0.5 dq' M dq.
  virtual double potential_energy(const Vec& q) = 0;

 private:
  Mat ct_M_, ct_C_;
  Vec ct_g_;
};

// n independent link inertias J_i (no gravity): the 1-DOF testbeds.
std::unique_ptr<LinkModel> make_inertia_link(const Vec& J);
// Inverted stick (one-wheel robot, Lee & Jung): I_eff ddq - m g l sin(q) = tau.
std::unique_ptr<LinkModel> make_inverted_stick(double inertia, double mgl);
// Two-link planar arm in a vertical plane, closed form. q1 from the horizontal x-axis,
// q2 relative; gravity along -y.  m, l, lc (centre of mass distance), I (about the COM).
std::unique_ptr<LinkModel> make_planar2(double m1, double m2, double l1, double l2, double lc1,
                                        double lc2, double I1, double I2, double g);
// Any URDF robot through Pinocchio.  Joints not in `joints` are locked at 0.
// dynamics: "auto" runs forward/inverse dynamics on flexjoint's RevoluteTree when every
// kept joint is a 1-DOF revolute joint and on Pinocchio otherwise; "native" requires the
// tree; "pinocchio" always uses Pinocchio's ABA/RNEA.
// Throws std::invalid_argument naming the file, the joint or the option.
std::unique_ptr<LinkModel> make_urdf_link(const std::string& urdf_path,
                                          const std::vector<std::string>& joints,
                                          const Eigen::Vector3d& gravity,
                                          const std::string& dynamics = "auto");
// Names of the 1-DOF actuated joints of a URDF (for error messages / listing).
std::vector<std::string> urdf_joint_names(const std::string& urdf_path);

}  // namespace flexjoint
