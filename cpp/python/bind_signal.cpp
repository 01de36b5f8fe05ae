// Binding of the time signals (signal.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/vector.h>

#include "bind.hpp"
#include "flexjoint/link_model.hpp"
#include "flexjoint/signal.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_signal(nb::module_& m) {
  nb::enum_<TermKind>(m, "TermKind")
      .value("constant", TermKind::Constant)
      .value("step", TermKind::Step)
      .value("pulse", TermKind::Pulse)
      .value("sine", TermKind::Sine)
      .value("quintic", TermKind::Quintic)
      .value("table", TermKind::Table)
      .value("ramp", TermKind::Ramp);

  nb::class_<SignalTerm>(m, "SignalTerm")
      .def(nb::init<>())
      .def_rw("kind", &SignalTerm::kind)
      .def_rw("a", &SignalTerm::a)
      .def_rw("b", &SignalTerm::b)
      .def_rw("t0", &SignalTerm::t0)
      .def_rw("t1", &SignalTerm::t1)
      .def_rw("f", &SignalTerm::f)
      .def_rw("phase", &SignalTerm::phase)
      .def_rw("ramp", &SignalTerm::ramp)
      .def_rw("ts", &SignalTerm::ts)
      .def_rw("ys", &SignalTerm::ys);

  nb::class_<Signal>(m, "Signal")
      .def(nb::init<>())
      .def("add", &Signal::add, "term"_a)
      .def_prop_ro("empty", &Signal::empty)
      .def(
          "eval",
          [](const Signal& s, const Vec& t) {
            Mat out(t.size(), 3);
            for (int i = 0; i < t.size(); ++i) {
              const SignalValue v = s.eval(t[i]);
              out(i, 0) = v.y;
              out(i, 1) = v.dy;
              out(i, 2) = v.ddy;
            }
            return out;
          },
          "t"_a, "Values and first two derivatives at the times t, shape (len(t), 3).");
}
