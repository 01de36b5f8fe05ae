#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

namespace {
std::unique_ptr<Plant> testbed(FrictionParams f, double K = 2e4) {
  Vec J(1);
  J[0] = 1.0;
  DriveParams d;
  d.B = 2.3;
  d.K = K;
  return std::make_unique<Plant>(make_inertia_link(J), std::vector<DriveParams>{d},
                                 std::vector<FrictionParams>{f});
}
}  // namespace

TEST_CASE("passive planar 2-DOF FJR conserves energy with RK4") {
  std::vector<DriveParams> d(2);
  for (auto& di : d) {
    di.B = 0.5;
    di.K = 2000.0;
  }
  Plant p(make_planar2(1.0, 1.0, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81), d,
          std::vector<FrictionParams>(2));
  PlantInputs in;
  in.resize(2);
  Vec x = Vec::Zero(10);
  x[0] = 0.3;
  x[1] = -0.2;
  x[4] = 0.31;
  x[5] = -0.2;
  const double E0 = p.energy(x);
  for (int k = 0; k < 10000; ++k) p.step(Integrator::RK4, 1e-4, in, x);
  CHECK(std::fabs(p.energy(x) - E0) / std::fabs(E0) < 1e-6);
}

TEST_CASE("LuGre pre-sliding: bristle deflection F/sigma0 under a sub-Coulomb torque") {
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 12.0;
  f.f_s = 14.0;
  f.v_s = 0.05;
  f.sigma0 = 1e5;
  f.sigma1 = 300.0;
  f.f_v = 1.0;
  auto plant = testbed(f);
  PlantInputs in;
  in.resize(1);
  in.tau_m[0] = 6.0;  // half the Coulomb level: sticks
  Vec x = Vec::Zero(5);
  for (auto m : {Integrator::RK4, Integrator::SemiImplicit}) {
    x.setZero();
    for (int k = 0; k < 20000; ++k) plant->step(m, 1e-4, in, x);
    // The free link is dragged along; the bristle deflection never exceeds g/sigma0.
    CHECK(std::isfinite(x[4]));
    CHECK(std::fabs(x[4]) <= (f.f_s + 1e-9) / f.sigma0 * 1.0001);
  }
}

TEST_CASE("engine: PD holds, rates, diverged runs keep samples") {
  FrictionParams none;
  auto sim = Simulator(testbed(none, 200.0), std::vector<SensorParams>(1), SimOptions{});
  Vec Kc(1), Kd(1);
  Kc[0] = 50.0;
  Kd[0] = 5.0;
  sim.add_block(std::make_shared<MotorPD>(Kc, Kd), 20);
  SignalTerm s;
  s.kind = TermKind::Step;
  s.a = 0.1;
  sim.set_reference(0, Signal({s}));
  SimLog log = sim.run(20.0);
  CHECK_FALSE(log.diverged);
  CHECK(log.samples == 200001);
  CHECK(log.theta.back() == doctest::Approx(0.1).epsilon(1e-3));

  // A negative-gain PD diverges; the log keeps what was computed.
  Kc[0] = -5000.0;
  auto sim2 = Simulator(testbed(none, 200.0), std::vector<SensorParams>(1), SimOptions{});
  sim2.add_block(std::make_shared<MotorPD>(Kc, Kd), 20);
  sim2.set_reference(0, Signal({s}));
  SimLog bad = sim2.run(100.0);
  CHECK(bad.diverged);
  CHECK(bad.samples > 1);
  CHECK(bad.t_diverged < 100.0);
  CHECK(bad.diverged_state.size() > 0);
}

namespace {
// The inertia link without its decoupled_inverse_inertia(): the plant then takes the
// general RK4 path (stage arrays, a forward-dynamics call per stage).
class CoupledInertia final : public LinkModel {
 public:
  explicit CoupledInertia(const Vec& J) : inner_(make_inertia_link(J)) {}
  int nq() const override { return inner_->nq(); }
  std::string name() const override { return "coupled_inertia"; }
  void forward_dynamics(const Vec& q, const Vec& dq, const Vec& tau, Vec& ddq) override {
    inner_->forward_dynamics(q, dq, tau, ddq);
  }
  void inverse_dynamics(const Vec& q, const Vec& dq, const Vec& ddq, Vec& tau) override {
    inner_->inverse_dynamics(q, dq, ddq, tau);
  }
  void gravity(const Vec& q, Vec& g) override { inner_->gravity(q, g); }
  void mass_matrix(const Vec& q, Mat& M) override { inner_->mass_matrix(q, M); }
  void coriolis_matrix(const Vec& q, const Vec& dq, Mat& C) override {
    inner_->coriolis_matrix(q, dq, C);
  }
  double potential_energy(const Vec& q) override { return inner_->potential_energy(q); }
  std::unique_ptr<LinkModel> clone() const override {
    return std::make_unique<CoupledInertia>(*this);
  }
  CoupledInertia(const CoupledInertia& o) : LinkModel(), inner_(o.inner_->clone()) {}

 private:
  std::unique_ptr<LinkModel> inner_;
};
}  // namespace

TEST_CASE("RK4 on independent inertias: the joint-by-joint step equals the general one") {
  // four joints, one of each friction kind, varying external torques on both sides, a
  // held motor torque that changes sign: every state bit for bit after each step
  Vec J(4);
  J << 1.0, 0.3, 2.5, 0.7;
  std::vector<DriveParams> d(4);
  std::vector<FrictionParams> f(4);
  for (int i = 0; i < 4; ++i) {
    d[i].B = 2.3 - 0.4 * i;
    d[i].K = 2e4 / (i + 1);
    d[i].D = 17.0 + i;
  }
  f[0].kind = FrictionKind::LuGre;
  f[0].f_c = 12.0;
  f[0].f_s = 14.0;
  f[0].v_s = 0.05;
  f[0].f_l = 0.02;
  f[0].sigma0 = 1e5;
  f[0].sigma1 = 50.0;
  f[0].f_v = 0.5;
  f[1].kind = FrictionKind::Stribeck;
  f[1].f_c = 3.0;
  f[1].f_s = 4.0;
  f[1].f_v = 0.2;
  f[2].kind = FrictionKind::Viscous;
  f[2].f_v = 0.7;
  Plant fast(make_inertia_link(J), d, f);
  Plant general(std::make_unique<CoupledInertia>(J), d, f);
  PlantInputs in;
  in.resize(4);
  in.ext_varying = true;
  Vec xa = Vec::Zero(20), xb = Vec::Zero(20);
  const double h = 1e-4;
  int moved = 0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * h;
    for (int i = 0; i < 4; ++i) {
      in.tau_m[i] = (k / 2500 % 2 ? -30.0 : 30.0) * (i + 1);
      in.tau_ext_l[i] = 5.0 * std::sin(3.0 * t + i);
      in.tau_ext_l_mid[i] = 5.0 * std::sin(3.0 * (t + 0.5 * h) + i);
      in.tau_ext_l_end[i] = 5.0 * std::sin(3.0 * (t + h) + i);
      in.tau_ext_m[i] = -2.0 * std::cos(5.0 * t);
      in.tau_ext_m_mid[i] = -2.0 * std::cos(5.0 * (t + 0.5 * h));
      in.tau_ext_m_end[i] = -2.0 * std::cos(5.0 * (t + h));
    }
    fast.step(Integrator::RK4, h, in, xa);
    general.step(Integrator::RK4, h, in, xb);
    bool same = true;
    for (int j = 0; j < 20; ++j) same &= std::memcmp(&xa[j], &xb[j], sizeof(double)) == 0;
    REQUIRE(same);
    moved += std::fabs(xa[12]) > 1e-3;  // the LuGre joint's motor moves
  }
  CHECK(moved > 1000);
  CHECK(xa[9] != 0.0);  // the Stribeck joint's motor moved
}
