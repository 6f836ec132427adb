// Placeholder-free smoke test: the paper's rod under a moderate wrench has a helix that the Cosserat ODE reproduces.
#include <gtest/gtest.h>

#include "helix_rod/reference/cosserat.h"
#include "helix_rod/equilibria/helix.h"

TEST(Smoke, PaperRodModerateWrenchMatchesIntegration) {
  const helix_rod::core::Rod rod = helix_rod::core::Rod::fromParameters(helix_rod::core::RodParameters{});
  const auto sol =
      helix_rod::core::solveWrench(rod, helix_rod::core::Vec3(0, 0, 0.5), helix_rod::core::Vec3(0.05, 0, 0.2));
  ASSERT_TRUE(sol.ok());
  for (const auto& b : sol.branches) {
    const auto r = helix_rod::core::integrateCosserat(rod.stiffness, helix_rod::core::tipState(b), rod.length, 0.0, 21);
    ASSERT_TRUE(r.ok);
    for (std::size_t i = 0; i < r.s.size(); ++i)
      EXPECT_LT((r.states[i].r - helix_rod::core::positionAt(b, r.s[i])).norm(), 1e-12 * rod.length);
  }
}
