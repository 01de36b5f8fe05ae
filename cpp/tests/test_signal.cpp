#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "flexjoint/dfilter.hpp"
#include "flexjoint/signal.hpp"

using namespace flexjoint;

TEST_CASE("quintic point-to-point: endpoints and derivatives by finite differences") {
  SignalTerm s;
  s.kind = TermKind::Quintic;
  s.a = 2.0;
  s.t0 = 1.0;
  s.t1 = 3.0;
  Signal sig({s});
  CHECK(sig.eval(0.5).y == doctest::Approx(0.0));
  CHECK(sig.eval(3.5).y == doctest::Approx(2.0));
  CHECK(sig.eval(2.0).y == doctest::Approx(1.0));
  const double h = 1e-6;
  for (double t : {1.3, 2.0, 2.7}) {
    const double fd = (sig.eval(t + h).y - sig.eval(t - h).y) / (2 * h);
    const double fdd = (sig.eval(t + h).dy - sig.eval(t - h).dy) / (2 * h);
    CHECK(sig.eval(t).dy == doctest::Approx(fd).epsilon(1e-6));
    CHECK(sig.eval(t).ddy == doctest::Approx(fdd).epsilon(1e-5));
  }
}

TEST_CASE("pulse with ramps and table interpolation") {
  SignalTerm p;
  p.kind = TermKind::Pulse;
  p.a = 15.0;
  p.t0 = 5.0;
  p.t1 = 10.0;
  p.ramp = 2.0;
  SignalTerm tab;
  tab.kind = TermKind::Table;
  tab.ts = {0.0, 1.0, 2.0};
  tab.ys = {0.0, 10.0, 0.0};
  Signal sig({p});
  CHECK(sig.eval(4.9).y == doctest::Approx(0.0));
  CHECK(sig.eval(6.0).y == doctest::Approx(7.5));
  CHECK(sig.eval(9.0).y == doctest::Approx(15.0));
  CHECK(sig.eval(11.0).y == doctest::Approx(7.5));
  CHECK(sig.eval(12.5).y == doctest::Approx(0.0));
  Signal t2({tab});
  CHECK(t2.eval(0.5).y == doctest::Approx(5.0));
  CHECK(t2.eval(1.5).dy == doctest::Approx(-10.0));
  CHECK(t2.eval(7.0).y == doctest::Approx(0.0));
}

TEST_CASE("discrete state-space filter: first-order low-pass step response") {
  // y[k+1] = a y[k] + (1 - a) u[k]
  const double a = 0.9;
  Eigen::MatrixXd A(1, 1);
  A(0, 0) = a;
  Eigen::VectorXd B(1);
  B[0] = 1.0 - a;
  Eigen::RowVectorXd C(1);
  C[0] = 1.0;
  DiscreteSS f(A, B, C, 0.0);
  CHECK(f.dc_gain() == doctest::Approx(1.0));
  double y = 0.0;
  for (int k = 0; k < 10; ++k) y = f.step(1.0);
  CHECK(y == doctest::Approx(1.0 - std::pow(a, 9)));
}

namespace {
SignalTerm term(TermKind k, double a, double t0, double t1, double ramp = 0.0) {
  SignalTerm s;
  s.kind = k;
  s.a = a;
  s.t0 = t0;
  s.t1 = t1;
  s.ramp = ramp;
  s.f = 0.7;
  s.b = 0.25;
  return s;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// values3 against value() at every time of `ts` (as the engine calls it: start, middle
// and end of a step of h), bit for bit.
void check_values3(const Signal& sig, const std::vector<double>& ts, double h) {
  for (double t : ts) {
    const double tt[3] = {t, t + 0.5 * h, t + h * (1.0 - 1e-9)};
    double y[3];
    sig.values3(tt, y);
    for (int k = 0; k < 3; ++k) {
      INFO("t = " << tt[k]);
      REQUIRE(same_bits(y[k], sig.value(tt[k])));
    }
  }
}
}  // namespace

TEST_CASE("values3 keeps the constant pieces of a signal: the same bits as value()") {
  // Every kind with its constant and varying branches; pulses with and without ramps,
  // a ramp longer than the hold, a quintic ending before it starts, a table.
  SignalTerm table = term(TermKind::Table, 0.0, 0.0, 0.0);
  table.ts = {1.0, 1.5, 2.5};
  table.ys = {0.3, -1.1, 0.7};
  const std::vector<SignalTerm> terms = {
      term(TermKind::Pulse, 15.0, 0.5, 1.0, 0.2), term(TermKind::Pulse, -3.0, 1.2, 1.3),
      term(TermKind::Pulse, 0.1, 2.0, 2.05, 0.3), term(TermKind::Step, 0.37, 1.7, 0.0),
      term(TermKind::Quintic, 1.3, 0.4, 0.9),     term(TermKind::Quintic, 2.0, 2.6, 2.2),
      term(TermKind::Constant, 0.1, 0.0, 0.0),    term(TermKind::Sine, 0.5, 2.8, 0.0),
      term(TermKind::Ramp, 0.2, 2.9, 0.0),        table};
  std::vector<double> grid;  // steps of 1e-3 s and every edge with its neighbours
  for (int k = 0; k <= 3200; ++k) grid.push_back(1e-3 * k);
  std::vector<double> edges;
  for (const auto& s : terms)
    for (double e : {s.t0, s.t1, s.t0 + s.ramp, s.t1 + s.ramp}) edges.push_back(e);
  for (double e : {1.0, 1.5, 2.5}) edges.push_back(e);
  for (double e : edges)
    for (double d : {-1e-4, -1e-12, 0.0, 1e-12, 1e-4}) {
      grid.push_back(e + d);
      grid.push_back(std::nextafter(e, -1.0));
      grid.push_back(std::nextafter(e, 9.0));
    }
  for (std::size_t i = 0; i < terms.size(); ++i) {  // each term alone
    Signal sig({terms[i]});
    check_values3(sig, grid, 1e-4);
  }
  Signal all(terms);
  check_values3(all, grid, 1e-4);
  std::vector<double> back(grid.rbegin(), grid.rend());  // backwards and jumping
  check_values3(all, back, 1e-4);
  check_values3(all, {0.1, 2.95, 0.1, 0.75, 0.1, 3.1, 0.2}, 1e-3);
  // a term added after values3 ran: the kept piece is dropped
  Signal grow({terms[3]});
  check_values3(grow, {0.1}, 1e-4);
  grow.add(terms[0]);
  check_values3(grow, {0.1, 0.6, 0.8, 1.5}, 1e-4);
}
