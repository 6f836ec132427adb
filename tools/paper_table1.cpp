// paper_table1: what the paper's Table 1 gives under each reading of its torque and angle, computed with the
// package's solvers; prints docs/paper_table1.md (markdown) on stdout.
//
//   rosrun helix_rod paper_table1 > docs/paper_table1.md      (or scripts/make_docs.sh)
//
// Table 1: F = 47.5 N, torque T = 9.5e-3 N m, E = 3.89e9 Pa, nu = 0.25, d = 0.5 cm, L = 40 mm,
// "initial helical angle arccos 0.2". Neither the torque's component nor the angle's definition is given.
// Readings of the angle: cos(theta0) = 0.2 (theta: tangent-axis angle, the paper's nutation angle) or
// cos(alpha0) = 0.2 (alpha = pi/2 - theta, the helix angle of physics.md §2).
// Readings of the torque: the whole tip torque, perpendicular or parallel to the force (inverse problem A:
// the angle is then an output), or one component of the axial problem B with the angle given: M_par, M3 or
// |M_perp|. For the readings with a given angle the remaining load follows from the helix relations (1)-(4) of
// physics.md §3; the package then solves that load (solveAxial) and the table reports its solution, with its
// residual and how well it reproduces the given angle.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "helix_rod/equilibria/general.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/util.h"

using namespace helix_rod::core;
namespace core = helix_rod::core;  // core::RodParameters, as the node writes it

namespace {

constexpr double kF = 47.5, kT = 9.5e-3;

core::RodParameters paperRod() {
  core::RodParameters p;
  p.youngs_modulus = 3.89e9;
  p.poisson_ratio = 0.25;
  p.diameter = 0.005;
  p.length = 0.040;
  return p;
}

struct Row {
  std::string angle, torque, branch;
  bool exists = false;
  std::string why;  // when !exists
  HelixBranch b;
  double angle_error = 0.0;  // |theta - theta0| when the angle is an input
};

void printRow(const Row& r, double d) {
  if (!r.exists) {
    std::printf("| %s | %s | %s | – | – | – | – | – | – | – | – | – | %s |\n", r.angle.c_str(), r.torque.c_str(),
                r.branch.c_str(), r.why.c_str());
    return;
  }
  const HelixBranch& b = r.b;
  const SelfContact c = helixSelfContact(b, d);
  const double strain = 0.5 * b.curvature * d;
  std::string note;
  if (b.status == Status::STRAIGHT) note = "straight twisted rod";
  if (c.contact) note += std::string(note.empty() ? "" : "; ") + "**self-intersecting**";
  if (strain > 0.05) note += std::string(note.empty() ? "" : "; ") + "strain beyond small-strain range";
  if (note.empty()) note = "ok";
  std::printf("| %s | %s | %s | %.4g | %.4f (%.2f°) | %.4f | %.4g | %.4g | %.4g | %.4g | %s | %.1e | %s |\n",
              r.angle.c_str(), r.torque.c_str(), r.branch.c_str(), b.radius * 1e3, b.theta, b.theta * 180 / kPi,
              std::cos(b.theta), b.pitch * 1e3, b.turns, b.axial_moment, b.twist_moment,
              b.tension ? "tension" : "compression", b.residual, note.c_str());
}

/// Readings with the angle given: the load (F along k, M_par, M3) implied by theta0 and one torque component,
/// each root of the relations; the package solves the load and must reproduce theta0.
std::vector<Row> axialReadings(const Rod& rod, const std::string& aname, double theta0) {
  std::vector<Row> rows;
  const double A = rod.stiffness.A, st = std::sin(theta0), ct = std::cos(theta0);
  auto solveLoad = [&](Row r, double F, double Mpar, double M3) {
    const Solution s = solveAxial(rod, F, Mpar, M3);
    if (!s.ok()) {
      r.exists = false;
      r.why = std::string("solver: ") + s.message;
    } else {
      r.exists = true;
      r.b = s.branches.front();
      r.angle_error = std::fabs(r.b.theta - theta0);
    }
    rows.push_back(r);
  };
  for (int sign : {+1, -1}) {  // force along +k (tension for cos(theta0) > 0) or along -k (compression)
    const double F = sign * kF;
    const std::string br = F * ct > 0 ? "tension" : "compression";
    // (a) T = M_par: (2) in w = chi sin/R: A w^2 - M_par w + F cos = 0.
    {
      const double disc = kT * kT - 4.0 * A * F * ct;
      Row r{aname, "M_par = T", br};
      if (disc < 0.0) {
        r.why = "no helix: M_par^2 < 4 A F cos(theta0) (" + std::to_string(kT * kT) + " < " +
                std::to_string(4.0 * A * F * ct) + ")";
        rows.push_back(r);
      } else {
        for (double sq : {+1.0, -1.0}) {
          const double w = (kT + sq * std::sqrt(disc)) / (2.0 * A);
          if (w == 0.0) continue;
          const double R = st / std::fabs(w), chi = w > 0 ? 1.0 : -1.0;
          const double M3 = kT * ct + chi * F * R * st;  // (4)
          solveLoad(r, F, kT, M3);
        }
      }
    }
    // (b) T = M3: F R^2 - chi M3 sin R + A sin^2 cos = 0 (from (2) and (4)).
    {
      const double disc = kT * kT * st * st - 4.0 * F * A * st * st * ct;
      Row r{aname, "M3 = T", br};
      if (disc < 0.0) {
        r.why = "no helix: M3^2 < 4 A F cos(theta0)";
        rows.push_back(r);
      } else {
        bool any = false;
        for (double chi : {+1.0, -1.0})
          for (double sq : {+1.0, -1.0}) {
            const double R = (chi * kT * st + sq * std::sqrt(disc)) / (2.0 * F);
            if (!(R > 0.0)) continue;
            const double Mpar = chi * (F * R * R * ct + A * st * st) / (R * st);  // (2)
            solveLoad(r, F, Mpar, kT);
            any = true;
          }
        if (!any) {
          r.why = "no helix: no positive radius";
          rows.push_back(r);
        }
      }
    }
    // (c) T = |M_perp| = |F| R: R = T/|F|, M_par from (2), M3 from (4), chi = +1.
    {
      Row r{aname, "abs(M_perp) = T", br};
      const double R = kT / kF;
      const double Mpar = (F * R * R * ct + A * st * st) / (R * st), M3 = Mpar * ct + F * R * st;
      solveLoad(r, F, Mpar, M3);
    }
  }
  return rows;
}

}  // namespace

int main() {
  const core::RodParameters p = paperRod();
  const Rod rod = Rod::fromParameters(p);
  const double A = rod.stiffness.A, C = rod.stiffness.C;
  std::printf("# The paper's Table 1 under each reading\n\n");
  std::printf("Generated by `rosrun helix_rod paper_table1 > docs/paper_table1.md` (source: tools/paper_table1.cpp);"
              " do not edit by hand.\n\n");
  std::printf("Table 1: F = %.1f N, torque T = %.1e N m, E = %.3g Pa, nu = %.2f, d = %.1f mm, L = %.0f mm, initial "
              "helical angle arccos 0.2. Stiffnesses: A = E pi d^4/64 = %.5g N m^2, C = A/(1 + nu) = %.5g N m^2.\n\n",
              kF, kT, p.youngs_modulus, p.poisson_ratio, p.diameter * 1e3, p.length * 1e3, A, C);
  std::printf("The table says neither which component of the moment the torque is nor which angle is meant. "
              "Each row is one reading, solved by the package (`solveWrench` for a whole tip torque, "
              "`solveAxial` for the load that a given angle and torque component imply, physics.md §3-§5). "
              "Columns: R [mm], theta (tangent-axis angle), cos(theta), signed pitch [mm], turns on L, M_par and "
              "M3 [N m], branch, equilibrium residual. *Self-intersecting*: parts of the rod more than a half "
              "turn apart come closer than d (or the curvature radius is below d/2), `self_contact` in "
              "RodConfiguration; *strain*: kappa d/2 > 0.05, where the linear-elastic Kirchhoff rod no longer "
              "applies.\n\n");
  std::printf("| angle reading | torque reading | branch | R [mm] | theta | cos theta | pitch [mm] | turns | M_par "
              "| M3 | tension | residual | note |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  double worst_angle = 0.0, compression_turns = 0.0;
  // Inverse problem A: the whole torque perpendicular or parallel to the force; the angle is an output.
  {
    const Solution s = solveWrench(rod, Vec3(0, 0, kF), Vec3(kT, 0, 0));
    for (const HelixBranch& b : s.branches) {
      Row r{"(output)", "tip torque T ⊥ F", "branch β = " + std::to_string(b.beta).substr(0, 7), true, "", b};
      printRow(r, p.diameter);
    }
    const Solution s2 = solveWrench(rod, Vec3(0, 0, kF), Vec3(0, 0, kT));
    for (const HelixBranch& b : s2.branches) {
      Row r{"(output)", "tip torque T ∥ F", std::string(toString(b.status)), true, "", b};
      printRow(r, p.diameter);
    }
  }
  const double th_nut = std::acos(0.2), th_helix = 0.5 * kPi - std::acos(0.2);
  for (const auto& [name, th] : {std::pair<std::string, double>{"cos θ0 = 0.2", th_nut},
                                 std::pair<std::string, double>{"cos α0 = 0.2 (θ0 = π/2 − α0)", th_helix}})
    for (const Row& r : axialReadings(rod, name, th)) {
      printRow(r, p.diameter);
      if (r.exists) worst_angle = std::max(worst_angle, r.angle_error);
      if (r.exists && !r.b.tension && std::fabs(r.b.radius - kT / kF) > 1e-9)
        compression_turns = std::max(compression_turns, r.b.turns);
    }
  std::printf("\nEvery row with a given angle reproduces it: the largest |theta - theta0| of the package's "
              "solution is %.1e rad.\n\n", worst_angle);

  // The reading the launch files use.
  const double F0 = kF, R0 = 0.005, g0 = 0.2, s0 = std::sqrt(1 - g0 * g0);
  const double Mpar0 = (F0 * R0 * R0 * g0 + A * s0 * s0) / (R0 * s0);
  const Solution fig = solveWrench(rod, Vec3(0, 0, F0), Vec3(F0 * R0, 0, Mpar0));
  const HelixBranch& fb = fig.branches.at(selectBranch(fig, nullptr));
  const SelfContact fc = helixSelfContact(fb, p.diameter);
  std::printf("## What follows\n\n");
  std::printf("- With the paper's own torque T = 9.5e-3 N m no reading gives a helix that a 40 mm rod of 5 mm "
              "diameter can take: every reading with a given angle is either impossible (no tension helix at "
              "all when T is M_par or M3: the Greenhill-type condition T^2 >= 4 A F cos(theta0) fails by five "
              "orders of magnitude), or a coil of radius T/F = %.2f mm, far thinner than the rod itself "
              "(self-intersecting, or a wavy rod with strain far beyond the elastic range), or a compression "
              "branch of at most %.2f turns on L: a bent rod, not a helix. Read as a whole tip torque, T leaves the "
              "rod nearly straight (R = 0.2 mm, theta within 0.3 degrees of pi).\n",
              kT / kF * 1e3, compression_turns);
  std::printf("- The paper's stated process (Fig. 4: radius shrinks, helix angle grows as the force rises, the "
              "limit is the straight rod) is what the **tension branch under a fixed tip torque** does: R = "
              "|M_perp|/F falls as F rises, theta falls towards 0 (alpha = pi/2 - theta grows towards pi/2), until "
              "the branch ends at its fold near M_par^2/(4A).\n");
  std::printf("- `launch/paper_fig4.launch` therefore keeps the paper's rod, its force 47.5 N and its angle in "
              "the reading cos(theta0) = 0.2, and takes the torque that holds that helix with a visible radius "
              "R0 = 5 mm: M_perp = F R0 = %.4g N m, M_par = %.5g N m (from (2)). The package's solution at "
              "47.5 N: R = %.4g mm, cos(theta) = %.6f, %.3f turns, pitch %.3f mm (%s), %s; the force then rises to "
              "1100 N, below the fold at ~%.0f N (test/node/test_ramp.test checks the trend over 250 steps).\n",
              F0 * R0, Mpar0, fb.radius * 1e3, std::cos(fb.theta), fb.turns, fb.pitch * 1e3,
              fc.contact ? "self-intersecting" : "no self-contact", fb.tension ? "tension" : "compression",
              Mpar0 * Mpar0 / (4 * A));
  // The demo's cable: the same material, d = 0.1 mm, L = 150 mm, the same start helix, forces scaled by its
  // bending stiffness (launch/demo.launch).
  core::RodParameters pc = p;
  pc.diameter = 1e-4;
  pc.length = 0.15;
  const Rod cable = Rod::fromParameters(pc);
  const double Fc = F0 * cable.stiffness.A / A, Mc = (Fc * R0 * R0 * g0 + cable.stiffness.A * s0 * s0) / (R0 * s0);
  const Solution cs = solveWrench(cable, Vec3(0, 0, Fc), Vec3(Fc * R0, 0, Mc));
  const HelixBranch& cb = cs.branches.at(selectBranch(cs, nullptr));
  std::printf("- A whole turn on L needs a bending strain of about pi d / L = %.2f: the paper's rod cannot show "
              "whole coils within its elastic range (its helix above has a bending strain kappa d/2 = %.2f). "
              "`launch/demo.launch` (the main job) plays the same process on it and, side by side, on a thin "
              "cable of the same material, d = %.1f mm, L = %.0f mm, from the same helix with its forces scaled "
              "by the stiffness ratio %.3g (F0 = %.3g N, M_perp = %.3g N m, M_par = %.5g N m). The package's "
              "solution for the cable: R = %.4g mm, cos(theta) = %.6f, %.3f turns at a bending strain of %.2f %% "
              "(%s).\n",
              kPi * p.diameter / p.length, fb.curvature * p.diameter / 2, pc.diameter * 1e3, pc.length * 1e3,
              cable.stiffness.A / A, Fc, Fc * R0, Mc, cb.radius * 1e3, std::cos(cb.theta), cb.turns,
              100 * cb.curvature * pc.diameter / 2, cb.tension ? "tension" : "compression");
  return 0;
}
