// Internal header of the binding units of flexjoint._core: one unit per header of the
// core (bind_<concept>.cpp defines bind_<concept>(m)); module.cpp calls them in an order
// where every base class is registered before the classes derived from it.
#pragma once
#include <nanobind/nanobind.h>

#include <string>

#include "flexjoint/checks.hpp"

namespace nb = nanobind;

void bind_link_model(nb::module_& m);             // link_model.hpp
void bind_signal(nb::module_& m);                 // signal.hpp
void bind_dfilter(nb::module_& m);                // dfilter.hpp
void bind_design_json(nb::module_& m);            // design_json.hpp
void bind_friction(nb::module_& m);               // friction.hpp
void bind_engine(nb::module_& m);                 // block.hpp, basic_blocks.hpp, simulator.hpp
void bind_compiled_block(nb::module_& m);         // compiled_block.hpp
void bind_friction_compensation(nb::module_& m);  // friction_compensation.hpp
void bind_motor_controllers(nb::module_& m);      // motor_controllers.hpp
void bind_dob(nb::module_& m);                    // dob.hpp
void bind_cascade(nb::module_& m);                // cascade.hpp
void bind_batch(nb::module_& m);                  // batch.hpp

namespace flexjoint {
struct SimLog;
}
// The log of a run as a dict of numpy arrays (bind_engine.cpp; SimulationResult.from_core).
nb::dict sim_log_to_dict(flexjoint::SimLog&& log);

// Every array argument of a binding is checked before it reaches the core's raw loops:
// ValueError "<fn>: <arg> has 3 values, expected 7 (one per joint)".
inline void check_arg(const char* fn, const char* arg, Eigen::Index got, Eigen::Index expected,
                      const char* meaning = "one per joint") {
  flexjoint::check_length(std::string(fn) + ": " + arg, got, expected, meaning);
}
