// Binding of the disturbance observers (dob.hpp).  Validation with readable messages
// happens in flexjoint.sim.controllers.dob; the checks here are a safety net.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/map.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bind.hpp"
#include "flexjoint/dob.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_dob(nb::module_& m) {
  nb::class_<MotorDOB, Block>(m, "MotorDOB")
      .def(nb::init<std::shared_ptr<Block>, const Vec&, const Vec&, std::vector<DiscreteSS>,
                    const Vec&, bool, const Vec&>(),
           "inner"_a, "Bn"_a, "Dn"_a, "C0"_a, "c1"_a, "estimated_feedback"_a, "passivity_eps"_a,
           "Kim & Chung motor-side DOB: tau_a = C0(z) e_n + c1 (dtheta_n - dtheta).")
      .def_prop_ro("inner", &MotorDOB::inner)
      .def_prop_ro("estimated_feedback", &MotorDOB::estimated_feedback)
      .def_prop_ro("theta_n", [](const MotorDOB& b) { return Vec(b.theta_n()); })
      .def_prop_ro("dtheta_n", [](const MotorDOB& b) { return Vec(b.dtheta_n()); });
  m.def(
      "motor_dob_kernel",
      [](double Bn, double Dn, double c1, double eps, double Ts) {
        fj_motor_dob k;
        fj_motor_dob_configure(&k, Bn, Dn, c1, eps, Ts);
        return std::map<std::string, double>{{"c1", k.c1},   {"eps", k.eps}, {"phi", k.phi},
                                             {"psi", k.psi}, {"gw", k.gw},   {"gth", k.gth}};
      },
      "Bn"_a, "Dn"_a, "c1"_a, "eps"_a, "Ts"_a,
      "The parameters of the motor-DOB kernel (cpp/kernels/fj_motor_dob.h) of one joint at "
      "the period Ts, as MotorDOB::configure computes them.");
  nb::class_<ClassicDOB, Block>(m, "ClassicDOB")
      .def(nb::init<std::shared_ptr<Block>, std::vector<DiscreteSS>, std::vector<DiscreteSS>,
                    bool>(),
           "outer"_a, "pn_inv_q"_a, "q"_a, "measure_link"_a,
           "Classic DOB: d_hat = (Pn^-1 Q)(z) y - Q(z) u, u = v - d_hat.")
      .def_static("sections", &ClassicDOB::sections, "outer"_a, "pn_inv_q"_a, "q"_a,
                  "measure_link"_a,
                  "The classic DOB with both filters as second-order sections in the delta "
                  "operator (fj_sos.h): per joint the rows b0, b1, b2, a1, a2, flattened.")
      .def_prop_ro("outer", &ClassicDOB::outer)
      .def_prop_ro("realization", &ClassicDOB::realization);
}
