// The friction laws of friction.hpp: the plant's fast evaluation of the LuGre level g
// (1 / v_s precomputed, negligible Stribeck tail skipped) equals the plain one.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "flexjoint/friction.hpp"

using namespace flexjoint;

TEST_CASE("friction level: the hot-path form equals the plain form") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int model = 0; model < 3; ++model) {
    FrictionParams p;
    p.kind = FrictionKind::LuGre;
    p.f_c = model == 2 ? 0.0 : 12.0;  // f_c = 0: the tail is never skipped
    p.f_s = model == 1 ? p.f_c : 14.0;
    p.v_s = 0.05;
    p.f_l = 0.05;
    p.sigma0 = 1e5;
    const FrictionLevelCache c = friction_level_cache(p);
    CHECK(c.inv_vs == 1.0 / p.v_s);
    for (int k = 0; k < 20000; ++k) {
      const double v = U(rng) * std::pow(10.0, 3.0 * U(rng)), tau_s = 50.0 * U(rng);
      const double g = friction_level(p, v, tau_s), gf = friction_level(p, v, tau_s, &c);
      REQUIRE(std::fabs(gf - g) <= 2e-15 * g);  // a few ulp
      REQUIRE(std::fabs(lugre_rate(p, v, tau_s, &c) - lugre_rate(p, v, tau_s)) <=
              3e-15 * lugre_rate(p, v, tau_s));
    }
  }
}

TEST_CASE("friction level and steady friction: the documented formulas") {
  FrictionParams p;
  p.kind = FrictionKind::LuGre;
  p.f_c = 2.0;
  p.f_s = 3.0;
  p.v_s = 0.1;
  p.f_l = 0.1;
  p.f_v = 0.5;
  CHECK(friction_level(p, 0.0, -10.0) == doctest::Approx(3.0 + 1.0));
  CHECK(friction_level(p, 0.1, 0.0) == doctest::Approx(2.0 + std::exp(-1.0)));
  CHECK(steady_friction(p, 0.2, 0.0) == doctest::Approx(-(2.0 + std::exp(-4.0) + 0.1)));
  CHECK(steady_friction(p, -0.2, 0.0) == doctest::Approx(2.0 + std::exp(-4.0) + 0.1));
  CHECK(steady_friction(p, 0.0, 5.0) == 0.0);
  CHECK(lugre_torque(p, 1e-3, 0.5, 0.2) == -(p.sigma0 * 1e-3 + p.sigma1 * 0.5 + p.f_v * 0.2));
  p.kind = FrictionKind::Coulomb;
  CHECK(steady_friction(p, 0.2, 0.0) == static_friction(p, 0.2, 0.0));
}
