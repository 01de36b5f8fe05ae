// Scalar time signals with their first two derivatives: external torques and reference
// trajectories.  A Signal is a sum of terms; each term is evaluated in closed form, so a
// reference's velocity and acceleration are exact.
#pragma once
#include <vector>

namespace flexjoint {

enum class TermKind : int {
  Constant = 0,  // a
  Step = 1,      // a for t >= t0
  Pulse = 2,     // a on [t0, t1), with linear ramps of duration `ramp` at both edges
  Sine = 3,      // a sin(2 pi f (t - t0) + phase) for t >= t0 (+ offset b)
  Quintic = 4,   // point-to-point from 0 at t0 to a at t1, quintic (zero vel/acc ends)
  Table = 5,     // piecewise-linear through (ts[i], ys[i]); held constant outside
  Ramp = 6,      // a (t - t0) for t >= t0
};

struct SignalTerm {
  TermKind kind = TermKind::Constant;
  double a = 0.0, b = 0.0, t0 = 0.0, t1 = 0.0, f = 0.0, phase = 0.0, ramp = 0.0;
  std::vector<double> ts, ys;
};

struct SignalValue {
  double y = 0.0, dy = 0.0, ddy = 0.0;
};

class Signal {
 public:
  Signal() = default;
  // Both check each term (a table needs as many finite ys as finite ts, ts increasing; a
  // one-point table is a constant) and throw std::invalid_argument naming the problem.
  explicit Signal(std::vector<SignalTerm> terms);
  void add(const SignalTerm& term);
  bool empty() const { return terms_.empty(); }
  // Value and derivatives at time t [s] (all NaN for a NaN t); allocation free.
  SignalValue eval(double t) const;
  // eval(t).y without the derivatives (the same operations for the value).
  double value(double t) const;
  // value() at three times (y[k] = value(t[k]), the same numbers) in one pass over the
  // terms: the engine's external torques at the start, middle and end of a step.
  // It keeps the last piece of time on which every term is constant ([piece_lo_,
  // piece_hi_), value piece_y_, computed by the same operations): three times inside it
  // take that value without a pass over the terms (a load pulse is constant most of a
  // run).  Not for concurrent calls on one Signal (each simulator owns its signals).
  void values3(const double t[3], double y[3]) const;
  const std::vector<SignalTerm>& terms() const { return terms_; }

 private:
  std::vector<SignalTerm> terms_;
  mutable double piece_lo_ = 1.0, piece_hi_ = 0.0, piece_y_ = 0.0;  // empty: lo > hi
};

}  // namespace flexjoint
