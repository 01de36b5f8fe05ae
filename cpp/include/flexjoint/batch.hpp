// The batched engine: N runs of one scenario structure (same number of joints, physics
// step, integrator and log interval; any drive, friction, sensor, seed and controller
// parameters) stepped together in one call.
//
// Each run keeps its own Simulator: its sensors, signals and controller blocks step per run
// exactly as in Simulator::run (one place: BatchSimulator::run_controllers).  The plant of
// runs whose link is a set of independent inertias (the 1-DOF testbeds) integrated with RK4
// is stepped across runs in structure-of-arrays lanes, four runs per 256-bit register (AVX2
// when the CPU has it, chosen at run time; the same code on two SSE2 halves otherwise).
// The lanes perform the one-at-a-time plant's operations in its order, without fused
// multiply-adds, so every run's log is bit-identical to Simulator::run's.  Any other plant
// (URDF and closed-form multi-DOF links, the semi-implicit integrator, friction kinds that
// differ between runs at one joint) is stepped per run inside the same call.
//
// A run that diverges stops alone (its log says so, as Simulator::run's does); the others
// continue unchanged.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "flexjoint/simulator.hpp"

namespace flexjoint {

struct BatchLanes;  // batch.cpp: the structure-of-arrays plant data of four runs

class BatchSimulator {
 public:
  // The runs are not owned; they must outlive the batch.  Throws std::invalid_argument
  // naming the run ("runs[3].h: got ..., expected the batch's 1e-4 s") unless every run
  // has the first run's n, h, integrator and log_every.
  explicit BatchSimulator(std::vector<Simulator*> runs);
  ~BatchSimulator();
  BatchSimulator(const BatchSimulator&) = delete;
  BatchSimulator& operator=(const BatchSimulator&) = delete;
  std::size_t size() const { return runs_.size(); }
  // Whether the plants are stepped in SIMD lanes (else per run).
  bool vectorised() const { return vectorised_; }
  // "avx2" or "generic": the lane code this CPU runs.
  static std::string simd_path();
  // Runs every simulator for `duration` seconds from t = 0, as Simulator::run does for one.
  // Throws LogBudgetError (prefixed "runs[i]: ") before allocating any log when one run's
  // log would pass its memory budget.
  std::vector<SimLog> run(double duration);
  // Lower-level API for benchmarks: reset() resets every run, step() advances all runs
  // by one physics step (no logging, no divergence check; the lanes hold the state
  // taken at reset()).
  void reset();
  void step();

 private:
  void build_lanes(const std::vector<std::size_t>& active);
  void run_controllers(std::size_t r);  // sensors, signals and blocks of run r for one step
  void step_plants(const std::vector<std::size_t>& active);
  void advance(std::size_t r);
  std::vector<Simulator*> runs_;
  bool vectorised_ = false;
  int n_ = 0;
  double h_ = 0.0;
  std::vector<BatchLanes> lanes_;
  std::vector<std::size_t> all_;
};

}  // namespace flexjoint
