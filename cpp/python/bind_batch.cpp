// Binding of the batched engine (batch.hpp): runs of one structure stepped together, the
// GIL released for the whole call so that a thread pool runs batches on every core.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bind.hpp"
#include "flexjoint/batch.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_batch(nb::module_& m) {
  m.def("batch_simd_path", &BatchSimulator::simd_path,
        "The lane code the batched engine runs on this CPU: 'avx2' or 'generic'.");
  m.def("batch_exp_path", &BatchSimulator::exp_path,
        "How the batched engine's exact mode computes the Stribeck exponential on this "
        "machine: 'vector' (the bits of glibc's exp, four lanes a call) or 'libm'.");
  nb::class_<BatchSimulator>(m, "BatchSimulator")
      .def(nb::init<std::vector<Simulator*>, bool, const std::string&>(), "runs"_a,
           "exact"_a = true, "lanes"_a = "", nb::keep_alive<1, 2>(),
           "The runs (Simulators of one structure: n, h, integrator, log_every) are stepped "
           "together; each Simulator belongs to one batch and one thread at a time.  exact: "
           "logs bit-identical to Simulator.run's (False: the Stribeck exponential of the "
           "SIMD lanes by a vector exp, results within about 1e-12 relative, not bit for bit).  "
           "lanes: the lane code ('generic', 'avx2', 'avx2-fma': the same numbers; for tests), "
           "'' for the best this CPU runs.")
      .def_prop_ro("size", &BatchSimulator::size)
      .def_prop_ro("vectorised", &BatchSimulator::vectorised,
                   "Whether the plants are stepped in SIMD lanes (else one run at a time).")
      .def_prop_ro("lane_code", &BatchSimulator::lane_code,
                   "The lane code this batch runs: 'avx2-fma', 'avx2' or 'generic'.")
      .def_prop_ro("exact", &BatchSimulator::exact,
                   "Whether the logs are bit-identical to Simulator.run's.")
      .def(
          "run",
          [](BatchSimulator& b, double duration) {
            std::vector<SimLog> logs;
            {
              nb::gil_scoped_release r;
              logs = b.run(duration);
            }
            nb::list out;
            for (SimLog& log : logs) out.append(sim_log_to_dict(std::move(log)));
            return out;
          },
          "duration"_a,
          "Runs every simulator from t = 0; one log dict per run (a diverged run's log says "
          "so and ends where it stopped).")
      .def(
          "time_steps",
          [](BatchSimulator& b, long steps) {
            nb::gil_scoped_release r;
            b.reset();
            for (long i = 0; i < steps; ++i) b.step();
            b.sync();
          },
          "steps"_a,
          "reset(), then `steps` physics steps of every run, no logging, and every run's "
          "state brought up to date (for benchmarks: time it with the calling thread's CPU "
          "clock).");
}
