#include "flexjoint/signal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "flexjoint/checks.hpp"

namespace flexjoint {
namespace {

constexpr double kTwoPi = 6.283185307179586;

// Smooth-edged pulse: linear ramps of duration r at both edges (r = 0: ideal).
void pulse(const SignalTerm& s, double t, SignalValue& v) {
  const double r = s.ramp;
  if (r <= 0.0) {
    if (t >= s.t0 && t < s.t1) v.y += s.a;
    return;
  }
  if (t < s.t0 || t >= s.t1 + r) return;
  if (t < s.t0 + r) {
    v.y += s.a * (t - s.t0) / r;
    v.dy += s.a / r;
  } else if (t < s.t1) {
    v.y += s.a;
  } else {
    v.y += s.a * (1.0 - (t - s.t1) / r);
    v.dy -= s.a / r;
  }
}

void quintic(const SignalTerm& s, double t, SignalValue& v) {
  if (t <= s.t0) return;
  if (t >= s.t1) {
    v.y += s.a;
    return;
  }
  const double T = s.t1 - s.t0, x = (t - s.t0) / T;
  const double x2 = x * x, x3 = x2 * x;
  v.y += s.a * x3 * (10.0 - 15.0 * x + 6.0 * x2);
  v.dy += s.a * 30.0 * x2 * (1.0 - x) * (1.0 - x) / T;
  v.ddy += s.a * 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (T * T);
}

void table(const SignalTerm& s, double t, SignalValue& v) {
  const auto& ts = s.ts;
  const auto& ys = s.ys;
  if (ts.empty()) return;
  // (eval() has handled a NaN t; a one-point table is a constant)
  if (t <= ts.front() || ts.size() == 1) {
    v.y += ys.front();
    return;
  }
  if (t >= ts.back()) {
    v.y += ys.back();
    return;
  }
  // ts.front() < t < ts.back(): upper_bound returns an index in [1, size - 1]
  const auto it = std::upper_bound(ts.begin(), ts.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - ts.begin()) - 1;
  const double slope = (ys[i + 1] - ys[i]) / (ts[i + 1] - ts[i]);
  v.y += ys[i] + slope * (t - ts[i]);
  v.dy += slope;
}

void check_term(const SignalTerm& s) {
  if (s.kind != TermKind::Table) return;
  check_length("signal table: ys", static_cast<Eigen::Index>(s.ys.size()),
               static_cast<Eigen::Index>(s.ts.size()), "one per time in ts");
  for (std::size_t i = 0; i < s.ts.size(); ++i) {
    if (!std::isfinite(s.ts[i]))
      throw std::invalid_argument("signal table: ts[" + std::to_string(i) + "]: got " +
                                  fmt_number(s.ts[i]) + ", expected a finite time [s]");
    if (!std::isfinite(s.ys[i]))
      throw std::invalid_argument("signal table: ys[" + std::to_string(i) + "]: got " +
                                  fmt_number(s.ys[i]) + ", expected a finite value");
  }
  for (std::size_t i = 1; i < s.ts.size(); ++i)
    if (!(s.ts[i] > s.ts[i - 1]))
      throw std::invalid_argument("signal table: ts must increase, got ts[" +
                                  std::to_string(i - 1) + "] = " + std::to_string(s.ts[i - 1]) +
                                  ", ts[" + std::to_string(i) + "] = " + std::to_string(s.ts[i]));
}

}  // namespace

Signal::Signal(std::vector<SignalTerm> terms) : terms_(std::move(terms)) {
  for (const auto& s : terms_) check_term(s);
}

void Signal::add(const SignalTerm& term) {
  check_term(term);
  terms_.push_back(term);
}

SignalValue Signal::eval(double t) const {
  SignalValue v;
  if (std::isnan(t)) {
    // no term is defined at an unknown time (and a table must not search with it)
    const double nan = std::nan("");
    return {nan, nan, nan};
  }
  for (const auto& s : terms_) {
    switch (s.kind) {
      case TermKind::Constant:
        v.y += s.a;
        break;
      case TermKind::Step:
        if (t >= s.t0) v.y += s.a;
        break;
      case TermKind::Pulse:
        pulse(s, t, v);
        break;
      case TermKind::Sine:
        if (t >= s.t0) {
          const double w = kTwoPi * s.f, arg = w * (t - s.t0) + s.phase;
          v.y += s.a * std::sin(arg) + s.b;
          v.dy += s.a * w * std::cos(arg);
          v.ddy -= s.a * w * w * std::sin(arg);
        }
        break;
      case TermKind::Quintic:
        quintic(s, t, v);
        break;
      case TermKind::Table:
        table(s, t, v);
        break;
      case TermKind::Ramp:
        if (t >= s.t0) {
          v.y += s.a * (t - s.t0);
          v.dy += s.a;
        }
        break;
    }
  }
  return v;
}

}  // namespace flexjoint
