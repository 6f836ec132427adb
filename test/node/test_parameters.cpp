// The node's parameter tables against cfg/HelixRod.cfg (a plain gtest: no master). Every live table row is a cfg
// parameter of the same name, type and level and vice versa; the cfg's defaults are the built-in ones; toConfig and
// fromConfig copy every live parameter.
#include <gtest/gtest.h>

#include "helix_rod/ros/parameters.h"

using namespace helix_rod;
using namespace helix_rod::core;  // NodeParameters, changedLevels

TEST(Parameters, TablesAndTheCfgListTheSameLiveParameters) { EXPECT_EQ(compareWithConfig(), ""); }

TEST(Parameters, CfgDefaultsAreTheBuiltInOnes) {
  NodeParameters p;
  fromConfig(HelixRodConfig::__getDefault__(), &p);
  EXPECT_EQ(changedLevels(p, NodeParameters()), 0u);
}

TEST(Parameters, ToConfigAndFromConfigCopyEveryLiveParameter) {
  NodeParameters p;
  p.rod.youngs_modulus = 2e11;
  p.rod.poisson_ratio = 0.3;
  p.rod.diameter = 0.002;
  p.rod.length = 0.5;
  p.boundary = "clamped";
  p.adaptive_sampling = false;
  p.samples = 33;
  p.chord_tolerance = 0.05;
  p.min_samples = 4;
  p.max_samples = 400;
  p.tube_sides = 7;
  p.max_tube_vertices = 1000;
  p.lod_pixels = 10.0;
  p.publish_tube = p.publish_centerline = p.publish_tf = p.publish_labels = false;
  p.publish_branches = true;
  p.display_rate = 5.0;
  p.tf_rate = 2.0;
  p.change_tolerance = 1e-3;
  p.compute_stability = p.prefer_stable = p.follow_branch = false;
  p.branch_jump = 0.1;
  p.search_budget = 3.0;
  p.tf_timeout = 1.0;
  p.tip_frame = "t";
  p.axis_frame = "a";
  p.grip_frame = "g";
  p.follow_rate = 25.0;
  p.density = 7850.0;
  HelixRodConfig c{};
  toConfig(p, &c);
  EXPECT_EQ(c.diameter, 0.002);
  EXPECT_EQ(c.boundary, "clamped");
  EXPECT_EQ(c.tube_sides, 7);
  NodeParameters q;
  fromConfig(c, &q);
  EXPECT_EQ(changedLevels(p, q), 0u);
  EXPECT_EQ(q.base_frame, NodeParameters().base_frame);  // not live: never copied
}
