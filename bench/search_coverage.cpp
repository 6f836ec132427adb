// The completeness of the search for every equilibrium of a clamped rod (clamped_search.h, issue 15) against an
// independent multi-start of the shooting reference, on hard held-tip poses and dead loads of the steel rod;
// and its cost. Writes a markdown report (docs/clamped.md quotes it):
//   search_coverage [--starts 200] [--quick] [--out docs/data]
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "search_reference.h"

using namespace helix_rod;
using namespace helix_rod::search_reference;

int main(int argc, char** argv) {
  int starts = 200;
  bool quick = false;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--starts") && i + 1 < argc) starts = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
  }
  if (quick) starts = std::min(starts, 40);
  const Rod rod = steelRod();
  const auto tb = std::chrono::steady_clock::now();
  const ClampedAtlasInfo info = clampedAtlasInfo(rod);
  const double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count();
  std::ostringstream md;
  md << "Atlas (nu = 0.3, C/A = " << info.torsion_ratio << "): built in " << build << " s (" << info.evaluations
     << " chart evaluations; " << info.lattice_nodes << " lattice nodes, " << info.held_nodes << " held-stable, "
     << info.dead_nodes << " cantilever-stable), " << info.held_samples << " pose samples, " << info.dead_samples
     << " load samples, " << info.bytes / 1e6 << " MB.\n\n";
  md << "Reference: " << starts << " random starts per target (reference/multistart.h), polished to 1e-13.\n\n";
  md << "| target | reference distinct | stable: both | reference only | product only | product [ms] | reference [s] |\n";
  md << "|---|---|---|---|---|---|---|\n";
  int tb_ = 0, tr = 0, tp = 0;
  std::vector<Target> targets = hardPoses();
  for (const Target& t : hardLoads()) targets.push_back(t);
  for (const Target& t : targets) {
    const Coverage c = compare(rod, t, starts, !quick);
    tb_ += c.stable_both;
    tr += c.stable_reference_only;
    tp += c.stable_product_only;
    md << "| " << (t.held ? "pose " : "load ") << t.name << " | " << c.reference << " | " << c.stable_both << " | "
       << c.stable_reference_only << " | " << c.stable_product_only << " | " << c.product_seconds * 1e3 << " | "
       << c.reference_seconds << " |\n";
    std::printf("%-70s ref %3d  stable both %2d ref-only %2d product-only %2d  (%.2f ms)\n", t.name.c_str(), c.reference,
                c.stable_both, c.stable_reference_only, c.stable_product_only, c.product_seconds * 1e3);
    for (const Found& f : c.all)
      if (f.stability == Stability::STABLE && !f.in_product)
        std::printf("    missed: x = (%.3f %.3f %.3f | %.3f %.3f %.3f) margin %.4f hessian %.3g\n", f.x[0], f.x[1], f.x[2],
                    f.x[3], f.x[4], f.x[5], f.margin, f.hessian);
    std::fflush(stdout);
  }
  md << "| **total** | | **" << tb_ << "** | **" << tr << "** | **" << tp << "** | | |\n";
  std::printf("total stable: both %d, reference only %d, product only %d\n", tb_, tr, tp);
  if (!out.empty()) {
    std::ofstream f(out + "/search_coverage.md");
    f << md.str();
  }
  return 0;
}
