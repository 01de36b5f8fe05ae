// Rigid-body dynamics of a kinematic tree whose joints are all 1-DOF revolute joints,
// written for speed without Pinocchio: the articulated-body algorithm (forward dynamics)
// and the recursive Newton-Euler algorithm (inverse dynamics), both in world
// coordinates (Featherstone, Rigid Body Dynamics Algorithms, 2008, ch. 5 and 7), and the
// Slotine-Li form of the Newton-Euler recursion for  M(q) a + C(q,dq) v + g(q)  with the
// Christoffel-consistent C, body by body  B(I, v) = 1/2 (v x* I - I v x + (I v) xbar*)
// (Echeandia & Wensing, J. Comput. Nonlinear Dynam. 16(9), 2021) -- the same C as
// Pinocchio's computeCoriolisMatrix, without forming M or C.
//
// The tree is described once by plain numbers (typically extracted from a Pinocchio model
// in pinocchio_link.cpp) and every call then works on fixed-size 3x3 / 6x6 blocks with no
// variant dispatch and no heap allocation.  At construction each body frame is re-oriented
// so that its joint axis is the local z axis; a joint rotation then costs one sin/cos pair
// and 12 multiplications.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace flexjoint {

// One body and the revolute joint that connects it to its parent.
struct RevoluteBody {
  int parent = -1;                                         // parent body index, -1: fixed base
  Eigen::Matrix3d R_parent = Eigen::Matrix3d::Identity();  // joint frame in parent frame (q = 0)
  Eigen::Vector3d p_parent = Eigen::Vector3d::Zero();      // joint origin in parent frame [m]
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // rotation axis, joint frame (unit)
  double mass = 0.0;                                       // [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();           // centre of mass, joint frame [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();       // about the COM, joint frame [kg m^2]
};

class RevoluteTree {
 public:
  // Bodies are listed parents first (parent < index).  gravity: world frame [m/s^2].
  // Throws std::invalid_argument on a malformed description.
  RevoluteTree(const std::vector<RevoluteBody>& bodies, const Eigen::Vector3d& gravity);
  int nq() const { return static_cast<int>(fixed_.size()); }
  // ddq = M(q)^-1 (tau - C(q,dq) dq - g(q)).  Allocates nothing.
  void forward_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                        const Eigen::VectorXd& tau, Eigen::VectorXd& ddq);
  // tau = M(q) ddq + C(q,dq) dq + g(q).  Allocates nothing.
  void inverse_dynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                        const Eigen::VectorXd& ddq, Eigen::VectorXd& tau);
  // tau = M(q) a + C(q,dq) v (+ g(q)).  Allocates nothing.
  void computed_torque(const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                       const Eigen::VectorXd& v, const Eigen::VectorXd& a, bool with_gravity,
                       Eigen::VectorXd& tau);
  // g(q).  Allocates nothing.
  void gravity(const Eigen::VectorXd& q, Eigen::VectorXd& g);

  // Constant per-body data, in the re-oriented (axis = z) joint frame: what the forward
  // dynamics computes with besides the state (the batched engine's lanes read it,
  // cpp/src/batch.cpp).
  struct Fixed {
    int parent;
    Eigen::Matrix3d R;  // joint frame in the (re-oriented) parent frame at q = 0
    Eigen::Vector3d p;  // joint origin in the parent frame
    double mass;
    Eigen::Vector3d com;
    Eigen::Matrix3d inertia;
  };
  const std::vector<Fixed>& fixed() const { return fixed_; }
  const Eigen::Vector3d& gravity_vector() const { return gravity_; }

 private:
  using Vec3 = Eigen::Vector3d;
  using Mat3 = Eigen::Matrix3d;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  // Per-call workspace, world coordinates.  Spatial vectors are [angular; linear] about
  // the world origin.
  struct Work {
    double s, c;  // sin q, cos q
    Mat3 R;       // body orientation
    Vec3 p;       // joint origin
    Vec3 axis;    // S = [axis; p x axis]
    Vec3 moment;  // p x axis
    Vec3 w, v;    // spatial velocity
    Vec3 cw, cv;  // velocity-product acceleration  v x (S dq); then accelerations
    Vec3 wr, vr;  // reference velocity (computed_torque)
    Vec3 com;     // centre of mass
    Mat3 Ic;      // rotational inertia about the COM
    Mat6 IA;      // articulated inertia
    Vec6 pA;      // articulated bias force
    Vec6 U;       // IA S
    double D, u;
  };
  void kinematics(const Eigen::VectorXd& q, const Eigen::VectorXd& dq);
  // The hot loops on raw storage (revolute_tree.cpp): bit for bit the Eigen formulation
  // they replaced (kept as the reference in cpp/tests/test_revolute_tree.cpp).
  static void kinematics_kernel(const Fixed* fixed, Work* work, int n, const double* q,
                                const double* dq);
  static void passes_kernel(const Fixed* fixed, Work* work, int n, const double* gravity,
                            const double* tau, double* ddq);

  std::vector<Fixed> fixed_;
  std::vector<Work> work_;
  Eigen::VectorXd zero_;
  Vec3 gravity_;
};

}  // namespace flexjoint
