#include "helix_rod/material.h"

#include <cmath>
#include <sstream>

#include "helix_rod/util.h"

namespace helix_rod::core {

namespace {

std::string bad(const char* name, double value, const char* range) {
  std::ostringstream os;
  os.precision(6);
  os << "invalid " << name << " = " << value << ": valid range is " << range;
  return os.str();
}
}  // namespace

std::string validate(const RodParameters& rod) {
  // Upper bounds keep every derived quantity finite in double precision; they are far beyond any real rod.
  if (!(std::isfinite(rod.youngs_modulus) && rod.youngs_modulus > 0.0 && rod.youngs_modulus <= 1e15))
    return bad("youngs_modulus", rod.youngs_modulus, "(0, 1e15] Pa");
  if (!(std::isfinite(rod.poisson_ratio) && rod.poisson_ratio > -1.0 && rod.poisson_ratio <= 0.5))
    return bad("poisson_ratio", rod.poisson_ratio, "(-1, 0.5]");
  if (!(std::isfinite(rod.diameter) && rod.diameter >= 1e-12 && rod.diameter <= 10.0))
    return bad("diameter", rod.diameter, "[1e-12, 10] m");
  if (!(std::isfinite(rod.length) && rod.length > 0.0 && rod.length <= 1e6))
    return bad("length", rod.length, "(0, 1e6] m");
  return {};
}

Stiffness stiffness(const RodParameters& rod) {
  const double d2 = rod.diameter * rod.diameter;
  const double I = kPi * d2 * d2 / 64.0;
  Stiffness s;
  s.A = rod.youngs_modulus * I;
  s.C = s.A / (1.0 + rod.poisson_ratio);  // G J = E/(2(1+nu)) * 2 I
  return s;
}

}  // namespace helix_rod::core
