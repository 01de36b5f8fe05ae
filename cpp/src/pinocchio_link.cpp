// The only translation unit that includes Pinocchio: URDF parsing and the rigid-body
// algorithms (ABA, RNEA, CRBA, Coriolis matrix, gravity) behind the LinkModel interface.
// When every joint is a 1-DOF revolute joint, forward and inverse dynamics, gravity and
// the computed-torque form (the calls on the simulation's and the controllers' hot
// paths) go to flexjoint's own RevoluteTree, built from this model; Pinocchio keeps the
// mass matrix, Coriolis matrix and energies, and is the reference the tree is tested
// against.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "flexjoint/link_model.hpp"
#include "flexjoint/revolute_tree.hpp"

namespace flexjoint {
namespace {

namespace pin = pinocchio;

// The model as a RevoluteTree, or nothing when a joint is not a plain 1-DOF revolute
// joint (prismatic, helical, ...).  Each joint's axis is read off its motion subspace and
// checked against its placement at a test angle.
std::optional<RevoluteTree> as_revolute_tree(const pin::Model& model) {
  std::vector<RevoluteBody> bodies;
  for (pin::JointIndex j = 1; j < model.joints.size(); ++j) {
    const auto& jm = model.joints[j];
    if (jm.nq() != 1 || jm.nv() != 1 || jm.idx_v() != static_cast<int>(j) - 1) return std::nullopt;
    auto jd = jm.createData();
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq);
    const double angle = 0.7;
    q[jm.idx_q()] = angle;
    jm.calc(jd, q);
    const Eigen::Matrix<double, 6, 1> S = jd.S().matrix().col(0);  // [linear; angular]
    const Eigen::Vector3d axis = S.tail<3>();
    if (S.head<3>().norm() > 1e-12 || std::abs(axis.norm() - 1.0) > 1e-12) return std::nullopt;
    const pin::SE3 M = jd.M();
    const Eigen::Matrix3d expect = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    if (M.translation().norm() > 1e-12 || (M.rotation() - expect).norm() > 1e-12)
      return std::nullopt;
    RevoluteBody b;
    b.parent = static_cast<int>(model.parents[j]) - 1;
    b.R_parent = model.jointPlacements[j].rotation();
    b.p_parent = model.jointPlacements[j].translation();
    b.axis = axis;
    b.mass = model.inertias[j].mass();
    b.com = model.inertias[j].lever();
    b.inertia = model.inertias[j].inertia().matrix();
    bodies.push_back(b);
  }
  return RevoluteTree(bodies, model.gravity.linear());
}

class PinocchioLink final : public LinkModel {
 public:
  PinocchioLink(pin::Model model, std::string name, std::optional<RevoluteTree> tree)
      : model_(std::move(model)), data_(model_), name_(std::move(name)), tree_(std::move(tree)) {}
  PinocchioLink(const PinocchioLink& o)
      : model_(o.model_), data_(o.model_), name_(o.name_), tree_(o.tree_) {}
  int nq() const override { return model_.nv; }
  std::string name() const override { return name_; }
  void forward_dynamics(const Vec& q, const Vec& dq, const Vec& tau, Vec& ddq) override {
    if (tree_) return tree_->forward_dynamics(q, dq, tau, ddq);
    // WORLD convention: the same ddq (1e-14 relative) with fewer spatial transforms
    // per joint than LOCAL, Pinocchio's default (see docs/performance.md).
    pin::aba(model_, data_, q, dq, tau, pin::Convention::WORLD);
    ddq = data_.ddq;
  }
  void inverse_dynamics(const Vec& q, const Vec& dq, const Vec& ddq, Vec& tau) override {
    if (tree_) return tree_->inverse_dynamics(q, dq, ddq, tau);
    tau = pin::rnea(model_, data_, q, dq, ddq);
  }
  void gravity(const Vec& q, Vec& g) override {
    if (tree_) return tree_->gravity(q, g);
    g = pin::computeGeneralizedGravity(model_, data_, q);
  }
  void computed_torque(const Vec& q, const Vec& dq, const Vec& v, const Vec& a, bool with_gravity,
                       Vec& tau) override {
    if (tree_) return tree_->computed_torque(q, dq, v, a, with_gravity, tau);
    LinkModel::computed_torque(q, dq, v, a, with_gravity, tau);
  }
  void mass_matrix(const Vec& q, Mat& M) override {
    pin::crba(model_, data_, q);
    data_.M.triangularView<Eigen::StrictlyLower>() =
        data_.M.transpose().triangularView<Eigen::StrictlyLower>();
    M = data_.M;
  }
  void coriolis_matrix(const Vec& q, const Vec& dq, Mat& C) override {
    C = pin::computeCoriolisMatrix(model_, data_, q, dq);
  }
  double potential_energy(const Vec& q) override {
    return pin::computePotentialEnergy(model_, data_, q);
  }
  std::unique_ptr<LinkModel> clone() const override {
    return std::make_unique<PinocchioLink>(*this);
  }
  const RevoluteTree* revolute_tree() const override { return tree_ ? &*tree_ : nullptr; }

 private:
  pin::Model model_;
  pin::Data data_;
  std::string name_;
  std::optional<RevoluteTree> tree_;
};

pin::Model load(const std::string& path) {
  std::ifstream f(path);
  if (!f.good()) throw std::invalid_argument("urdf: file not found: " + path);
  pin::Model model;
  try {
    pin::urdf::buildModel(path, model);
  } catch (const std::exception& e) {
    throw std::invalid_argument("urdf: cannot parse " + path + ": " + e.what());
  }
  return model;
}

// A kept joint that moves no mass (a massless child link without descendants, or a point
// mass on its axis) makes M(q) singular and every forward dynamics NaN: refuse the model
// with the joint's name instead of a divergence at the first step.
void check_mass_matrix(const pin::Model& model, const std::vector<std::string>& joints,
                       const std::string& path) {
  pin::Data data(model);
  pin::crba(model, data, pin::neutral(model));
  const Eigen::MatrixXd M = data.M.selfadjointView<Eigen::Upper>();
  const double scale = M.diagonal().cwiseAbs().maxCoeff();
  for (int i = 0; i < M.rows(); ++i)
    if (!(M(i, i) > 1e-12 * scale) || !(M(i, i) > 0.0)) {
      char diag[32];
      std::snprintf(diag, sizeof diag, "%.3g", M(i, i));
      throw std::invalid_argument("robot.joints: joint '" + joints[i] +
                                  "' moves no mass: mass-matrix diagonal " + diag +
                                  " kg m^2 at q = 0 in " + path +
                                  "; expected a joint whose child link has an <inertial> (or "
                                  "leave it out: it is then locked)");
    }
  Eigen::LLT<Eigen::MatrixXd> llt(M);
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("robot.joints: the mass matrix of the kept joints of " + path +
                                " is singular at q = 0; expected a positive-definite one");
}

}  // namespace

std::vector<std::string> urdf_joint_names(const std::string& urdf_path) {
  pin::Model model = load(urdf_path);
  std::vector<std::string> names;
  for (pin::JointIndex j = 1; j < model.joints.size(); ++j)
    if (model.joints[j].nv() == 1) names.push_back(model.names[j]);
  return names;
}

std::unique_ptr<LinkModel> make_urdf_link(const std::string& urdf_path,
                                          const std::vector<std::string>& joints,
                                          const Eigen::Vector3d& gravity,
                                          const std::string& dynamics) {
  if (dynamics != "auto" && dynamics != "native" && dynamics != "pinocchio")
    throw std::invalid_argument("robot.dynamics: '" + dynamics +
                                "', expected 'auto', 'native' or 'pinocchio'");
  pin::Model full = load(urdf_path);
  std::vector<pin::JointIndex> keep;
  for (const auto& name : joints) {
    if (!full.existJointName(name))
      throw std::invalid_argument("robot.joints: unknown joint '" + name + "' in " + urdf_path);
    const auto id = full.getJointId(name);
    if (full.joints[id].nv() != 1)
      throw std::invalid_argument("robot.joints: joint '" + name + "' is not a 1-DOF joint");
    keep.push_back(id);
  }
  std::vector<pin::JointIndex> lock;
  for (pin::JointIndex j = 1; j < full.joints.size(); ++j) {
    bool kept = false;
    for (auto k : keep) kept = kept || (k == j);
    if (!kept) lock.push_back(j);
  }
  Eigen::VectorXd qref = pin::neutral(full);
  pin::Model reduced = lock.empty() ? full : pin::buildReducedModel(full, lock, qref);
  // Order of the reduced model's joints must match the requested order.
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const auto id = reduced.getJointId(joints[i]);
    if (reduced.idx_vs[id] != static_cast<int>(i))
      throw std::invalid_argument(
          "robot.joints: list the joints in the URDF's kinematic order (joint '" + joints[i] +
          "' is not at position " + std::to_string(i) + ")");
    if (reduced.nqs[id] != 1)
      throw std::invalid_argument("robot.joints: joint '" + joints[i] +
                                  "' has a non-Euclidean configuration (continuous joint)");
  }
  reduced.gravity.linear(gravity);
  check_mass_matrix(reduced, joints, urdf_path);
  std::optional<RevoluteTree> tree;
  if (dynamics != "pinocchio") tree = as_revolute_tree(reduced);
  if (dynamics == "native" && !tree)
    throw std::invalid_argument(
        "robot.dynamics: 'native' needs every kept joint to be a 1-DOF "
        "revolute joint; use 'auto' or 'pinocchio' for " +
        urdf_path);
  return std::make_unique<PinocchioLink>(std::move(reduced), urdf_path, std::move(tree));
}

}  // namespace flexjoint
