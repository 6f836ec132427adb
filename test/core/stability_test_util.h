// Helpers shared by the stability tests (test_equilibrium_stability*.cpp).
#pragma once

#include "helix_rod/equilibria/helix.h"
#include "helix_rod/reference/cosserat.h"

namespace helix_rod::core {
namespace stability_test {

/// The paper's rod (Table 1) with length @p L.
inline Rod paperRod(double L = 0.04) {
  RodParameters p;
  p.length = L;
  return Rod::fromParameters(p);
}

/// A straight rod along +x (the clamp of physics.md §10) with axial force F (signed along the tangent) and
/// twisting moment M3.
inline CosseratState straight(double F, double M3) {
  CosseratState st;
  st.D.col(0) = Vec3::UnitY();
  st.D.col(1) = Vec3::UnitZ();
  st.D.col(2) = Vec3::UnitX();
  st.n = F * Vec3::UnitX();
  st.m = M3 * Vec3::UnitX();
  return st;
}

}  // namespace stability_test
}  // namespace helix_rod::core
