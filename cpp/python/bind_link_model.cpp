// Binding of the link models (link_model.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include <chrono>
#include <stdexcept>

#include "bind.hpp"
#include "flexjoint/link_model.hpp"

using namespace nb::literals;
using namespace flexjoint;

namespace {

// q (and dq): one value per joint of the model.
void check_state(const LinkModel& l, const char* fn, const Vec& q, const Vec* dq = nullptr) {
  check_arg(fn, "q", q.size(), l.nq());
  if (dq) check_arg(fn, "dq", dq->size(), l.nq());
}

}  // namespace

void bind_link_model(nb::module_& m) {
  nb::class_<LinkModel>(m, "LinkModel")
      .def_prop_ro("nq", &LinkModel::nq)
      .def_prop_ro("name", &LinkModel::name)
      .def(
          "forward_dynamics",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& tau) {
            check_state(l, "forward_dynamics", q, &dq);
            check_arg("forward_dynamics", "tau", tau.size(), l.nq());
            Vec ddq(l.nq());
            l.forward_dynamics(q, dq, tau, ddq);
            return ddq;
          },
          "q"_a, "dq"_a, "tau"_a)
      .def(
          "inverse_dynamics",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& ddq) {
            check_state(l, "inverse_dynamics", q, &dq);
            check_arg("inverse_dynamics", "ddq", ddq.size(), l.nq());
            Vec tau(l.nq());
            l.inverse_dynamics(q, dq, ddq, tau);
            return tau;
          },
          "q"_a, "dq"_a, "ddq"_a)
      .def(
          "computed_torque",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& v, const Vec& a,
             bool with_gravity) {
            check_state(l, "computed_torque", q, &dq);
            check_arg("computed_torque", "v", v.size(), l.nq());
            check_arg("computed_torque", "a", a.size(), l.nq());
            Vec tau(l.nq());
            l.computed_torque(q, dq, v, a, with_gravity, tau);
            return tau;
          },
          "q"_a, "dq"_a, "v"_a, "a"_a, "with_gravity"_a = true, "M(q) a + C(q,dq) v (+ g(q)) [Nm].")
      .def(
          "gravity",
          [](LinkModel& l, const Vec& q) {
            check_state(l, "gravity", q);
            Vec g(l.nq());
            l.gravity(q, g);
            return g;
          },
          "q"_a)
      .def(
          "mass_matrix",
          [](LinkModel& l, const Vec& q) {
            check_state(l, "mass_matrix", q);
            Mat M(l.nq(), l.nq());
            l.mass_matrix(q, M);
            return M;
          },
          "q"_a)
      .def(
          "coriolis_matrix",
          [](LinkModel& l, const Vec& q, const Vec& dq) {
            check_state(l, "coriolis_matrix", q, &dq);
            Mat C(l.nq(), l.nq());
            l.coriolis_matrix(q, dq, C);
            return C;
          },
          "q"_a, "dq"_a)
      .def(
          "potential_energy",
          [](LinkModel& l, const Vec& q) {
            check_state(l, "potential_energy", q);
            return l.potential_energy(q);
          },
          "q"_a)
      .def("clone", &LinkModel::clone)
      .def(
          "time_forward_dynamics",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& tau, long calls) {
            check_state(l, "time_forward_dynamics", q, &dq);
            check_arg("time_forward_dynamics", "tau", tau.size(), l.nq());
            if (calls < 1)
              throw std::invalid_argument("time_forward_dynamics: calls is " +
                                          std::to_string(calls) + ", expected >= 1");
            Vec ddq(l.nq());
            nb::gil_scoped_release r;
            const auto t0 = std::chrono::steady_clock::now();
            for (long i = 0; i < calls; ++i) l.forward_dynamics(q, dq, tau, ddq);
            const auto t1 = std::chrono::steady_clock::now();
            return std::chrono::duration<double>(t1 - t0).count() / calls;
          },
          "q"_a, "dq"_a, "tau"_a, "calls"_a,
          "Mean wall time [s] of one native forward-dynamics call.");

  m.def("make_inertia_link", &make_inertia_link, "J"_a);
  m.def("make_inverted_stick", &make_inverted_stick, "inertia"_a, "mgl"_a);
  m.def("make_planar2", &make_planar2, "m1"_a, "m2"_a, "l1"_a, "l2"_a, "lc1"_a, "lc2"_a, "I1"_a,
        "I2"_a, "g"_a);
  m.def(
      "make_urdf_link",
      [](const std::string& path, const std::vector<std::string>& joints, const Vec& g,
         const std::string& dynamics) {
        check_arg("make_urdf_link", "gravity", g.size(), 3, "x, y, z [m/s^2]");
        return make_urdf_link(path, joints, Eigen::Vector3d(g[0], g[1], g[2]), dynamics);
      },
      "path"_a, "joints"_a, "gravity"_a, "dynamics"_a = "auto");
  m.def("urdf_joint_names", &urdf_joint_names, "path"_a);
}
