// The batched engine: N runs of one scenario structure (same number of joints, physics
// step, integrator and log interval; any drive, friction, sensor, seed and controller
// parameters) stepped together in one call.
//
// Each run keeps its own Simulator: its sensors and controller blocks step per run through
// the engine's own code (Simulator::prepare_inputs, or its tick_controllers on the run's
// ticks between log rows), so they compute what they compute in Simulator::run.  The plant of
// runs whose link is a set of independent inertias (the 1-DOF testbeds), or a RevoluteTree
// (URDF robots of revolute joints such as the Panda; every run's tree of the same shape, any
// masses, inertias, frames and gravity), integrated with RK4
// is stepped across runs in structure-of-arrays lanes, four runs per 256-bit register (AVX2,
// with FMA, when the CPU has it, chosen at run time; the same code on two SSE2 halves
// otherwise).  The lanes perform the one-at-a-time plant's operations in its order, without
// fused multiply-adds (but inside glibc's exp, whose own code fuses them), so every run's log
// is bit-identical to Simulator::run's (unless exact = false, below); a tree's forward
// dynamics in the lanes is RevoluteTree's kernels' operations in their order, lane by lane.
// Any other plant (URDF links on Pinocchio's ABA, closed-form multi-DOF links, the
// semi-implicit integrator, friction kinds that differ between runs at one joint, links of
// different kinds or tree shapes in one batch) is stepped per run inside the same call.
//
// Between the steps that need it, a lane group keeps its runs' plant state and inputs in
// the lanes: a run's Simulator gets its state back only when it samples its sensors, logs a
// row, diverges or ends; its controllers tick (and their zero-order hold is saturated into
// the lanes) only on their ticks; an external torque that every run of a group has with the
// same terms is evaluated once for the group (and once for all the groups that share it).  The
// numbers are the same as per run.
//
// `exact` (the default) keeps every log bit-identical to Simulator::run's: the lanes' Stribeck
// exponential is one vector call that gives glibc's exp bits where that was checked for
// this process (exp_path() == "vector"), else one libm call per lane.  With exact = false
// it is a vector exp of the batch's own (within 1 ulp of glibc's) on every machine: the
// logs then equal the one-at-a-time engine's to about 1e-12 relative, not bit for bit
// (<= 1e-12 over the closed-loop run of tests/sim/test_batch.py; the difference grows with
// a run's length: docs/engine.md).
//
// A run that diverges stops alone (its log says so, as Simulator::run's does); the others
// continue unchanged.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "flexjoint/simulator.hpp"

namespace flexjoint {

class RevoluteTree;
struct BatchLanes;  // batch.cpp: the structure-of-arrays plant data of four runs

class BatchSimulator {
 public:
  // The runs are not owned; they must outlive the batch.  Throws std::invalid_argument
  // naming the run ("runs[3].h: got ..., expected the batch's 1e-4 s") unless every run
  // has the first run's n, h, integrator and log_every.
  // `lanes`: the lane code, "generic", "avx2" or "avx2-fma" (all give the same numbers; for
  // tests), empty for the best this CPU runs; std::invalid_argument for one it cannot run.
  explicit BatchSimulator(std::vector<Simulator*> runs, bool exact = true,
                          const std::string& lanes = "");
  ~BatchSimulator();
  BatchSimulator(const BatchSimulator&) = delete;
  BatchSimulator& operator=(const BatchSimulator&) = delete;
  std::size_t size() const { return runs_.size(); }
  // Whether the plants are stepped in SIMD lanes (else per run).
  bool vectorised() const { return vectorised_; }
  // Whether the logs are bit-identical to Simulator::run's (see above).
  bool exact() const { return exact_; }
  // "avx2" or "generic": the width of the lane code this CPU runs.
  static std::string simd_path();
  // The lane code this batch runs: "avx2-fma" (a CPU with AVX2 and FMA), "avx2" or "generic".
  std::string lane_code() const;
  // How the exact mode's lanes compute the Stribeck exponential: "vector" (one call for
  // four lanes that gives the bits of this process's libm: glibc's FMA variant, checked
  // once a process against std::exp) or "libm" (one std::exp call per lane).
  static std::string exp_path();
  // Runs every simulator for `duration` seconds from t = 0, as Simulator::run does for one.
  // Throws LogBudgetError (prefixed "runs[i]: ") before allocating any log when one run's
  // log would pass its memory budget.
  std::vector<SimLog> run(double duration);
  // Lower-level API for benchmarks: reset() resets every run, step() advances all runs
  // by one physics step (no logging, no divergence check; the lanes hold the state
  // taken at reset(), and a run's Simulator::state() is current only after sync()).
  void reset();
  void step();
  void sync();

 private:
  void build_lanes(const std::vector<std::size_t>& active);
  void run_controllers(std::size_t r);  // sensors, signals and blocks of run r for one step
  void step_plants(const std::vector<std::size_t>& active);
  void advance(std::size_t r);
  // A run in the lanes keeps its own step counter and time only when it runs code of its
  // own (ticks, logs, diverges) or at sync(): the lanes step together, on the batch's k_.
  void clock(Simulator& s, long k);
  // Lane group L for one step: every run's inputs through prepare_inputs (and, with `log`,
  // a log row) and gathered into the lanes ("full"), or only what changes ("fast").
  void full_inputs(BatchLanes& L, std::vector<SimLog>* logs, std::vector<std::int64_t>* rows);
  void fast_inputs(BatchLanes& L);
  // after fast_inputs: each run's row of its log, its state and inputs from the lanes
  void log_lanes(const BatchLanes& L, std::vector<SimLog>& logs, std::vector<std::int64_t>& rows);
  void scatter(const BatchLanes& L, int lane);  // lane's state into its run's Simulator
  long next_event(std::size_t r) const;         // run r's next sensor sample or block tick
  // The lane groups from g stepped together (Ls, at most the lane code's count): how many.
  int together(std::size_t g, BatchLanes** Ls);
  std::vector<Simulator*> runs_;
  bool vectorised_ = false;
  bool tree_ = false;  // the lanes' links are RevoluteTrees (else independent inertias)
  bool exact_ = true;
  int lanes_code_ = 0;            // batch.cpp's LaneCode
  std::vector<long> next_event_;  // per run: the step of its next sample or tick
  int n_ = 0;
  double h_ = 0.0;
  std::vector<BatchLanes> lanes_;
  std::vector<std::size_t> all_;
  long k_ = 0;  // the steps the lanes have done since reset() or run()'s start
};

// For tests: RevoluteTree::forward_dynamics of four trees of one shape (the same parents)
// side by side in the lanes of the batched engine, lane code `lanes` as BatchSimulator's.
// q, dq, tau, ddq: n x 4 values, [i * 4 + l] joint i of trees[l].  std::invalid_argument for
// trees of another shape or a lane code this CPU does not run.
void batch_tree_forward_dynamics(const RevoluteTree* const trees[4], const double* q,
                                 const double* dq, const double* tau, double* ddq,
                                 const std::string& lanes = "");

}  // namespace flexjoint
