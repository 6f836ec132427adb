// Gravity, honestly (gravity.h, docs/manipulation.md §5).
#include "helix_rod/manipulation/gravity.h"

#include <cmath>
#include <cstdio>

#include "helix_rod/util.h"

namespace helix_rod::core {

GravityEstimate gravityEstimate(const core::RodParameters& rod, double density, double g, double bound) {
  GravityEstimate out;
  const std::string bad = validate(rod);
  if (!bad.empty()) {
    out.note = bad;
    return out;
  }
  if (!(density >= 0.0) || !std::isfinite(density) || !(g >= 0.0) || !std::isfinite(g)) {
    out.note = "the density and gravity must be finite and >= 0";
    return out;
  }
  if (density == 0.0) {
    out.note = "no density given: gravity not estimated";
    return out;
  }
  const double A = stiffness(rod).A, L = rod.length, d = rod.diameter;
  out.given = true;
  out.weight_per_length = density * g * kPi * d * d / 4.0;
  out.gravity_number = out.weight_per_length * L * L * L / A;
  out.sag_held = out.gravity_number / 384.0;
  out.sag_cantilever = out.gravity_number / 8.0;
  out.beyond_bound = out.sag_held > bound;
  char b[320];
  std::snprintf(b, sizeof(b),
                "gravity number w L^3/A = %.3g: estimated sag %.3g L held at both ends (%.3g L held by one end); %s",
                out.gravity_number, out.sag_held, out.sag_cantilever,
                out.beyond_bound ? "beyond the bound: the weightless model is the wrong one for this rod"
                                 : "within the bound (linear estimate for the straight rod; larger near a loss of "
                                   "stability)");
  out.note = b;
  return out;
}

void applyGravity(const GravityEstimate& g, RodReport* r) {
  r->gravity_number = g.given ? g.gravity_number : 0.0;
  r->gravity_sag = !g.given ? 0.0 : r->boundary == Boundary::BOTH_CLAMPED ? g.sag_held : g.sag_cantilever;
}

}  // namespace helix_rod::core
