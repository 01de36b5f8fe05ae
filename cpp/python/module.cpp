// Python binding of the native core (nanobind).  Thin: arrays in, arrays out; shaping
// and validation with readable errors happen in the Python layer (flexjoint.sim); the
// binding checks every array's length (ValueError naming the argument) so that a wrong
// length never reaches the core's raw loops.
#include "bind.hpp"

NB_MODULE(_core, m) {
  m.doc() = "flexjoint native core: plant, friction, integrators, sensors, blocks, engine";
  bind_link_model(m);
  bind_signal(m);
  bind_dfilter(m);
  bind_design_json(m);
  bind_friction(m);
  bind_engine(m);  // Bus, Block (the base of every block below), Simulator
  bind_compiled_block(m);
  bind_friction_compensation(m);
  bind_motor_controllers(m);
  bind_dob(m);
  bind_cascade(m);
  bind_batch(m);  // BatchSimulator (runs Simulators)
}
