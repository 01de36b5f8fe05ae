// Binding of the discrete state-space filters (dfilter.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>

#include "bind.hpp"
#include "flexjoint/dfilter.hpp"
#include "flexjoint/link_model.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_dfilter(nb::module_& m) {
  nb::class_<DiscreteSS>(m, "DiscreteSS")
      .def(nb::init<const Eigen::MatrixXd&, const Eigen::VectorXd&, const Eigen::RowVectorXd&,
                    double>(),
           "A"_a, "B"_a, "C"_a, "D"_a)
      .def_prop_ro("order", &DiscreteSS::order)
      .def("reset", &DiscreteSS::reset)
      .def("step", &DiscreteSS::step, "u"_a)
      .def("dc_gain", &DiscreteSS::dc_gain)
      .def(
          "filter",
          [](DiscreteSS& f, const Vec& u) {
            Vec y(u.size());
            for (int i = 0; i < u.size(); ++i) y[i] = f.step(u[i]);
            return y;
          },
          "u"_a);
}
