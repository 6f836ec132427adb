// Shared by the manipulation rostests (test_preview_tip_path.cpp, test_plan_tip_path.cpp; issue 18): the node's
// steel rod, a fixture that feeds ~tip_pose and calls ~preview_tip_path and ~plan_tip_path, and the independent
// checks of a held configuration (the Cosserat integrator and the discrete rod's Hessian, from
// test/core/manipulation_testing.h).
#pragma once

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>

#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <vector>

#include "../core/manipulation_testing.h"
#include "helix_rod/PlanTipPath.h"
#include "helix_rod/PreviewTipPath.h"
#include "helix_rod/RodConfiguration.h"

namespace manipulation_node {

using helix_rod::PlanTipPath;
using helix_rod::PreviewTipPath;
using helix_rod::RodConfiguration;
using helix_rod::core::Pose;
using helix_rod::core::Quat;
using helix_rod::core::Vec3;

/// The node's rod (the .test files): the steel rod.
inline const helix_rod::core::Rod& rod() {
  static const helix_rod::core::Rod r =
      helix_rod::core::Rod::fromParameters(helix_rod::core::manipulation_testing::steelRod());
  return r;
}
inline double length() { return rod().length; }

inline Vec3 vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
inline Vec3 vec(const geometry_msgs::Point& v) { return {v.x, v.y, v.z}; }
inline Quat quat(const geometry_msgs::Quaternion& q) { return Quat(q.w, q.x, q.y, q.z); }
inline Pose pose(const geometry_msgs::Pose& m) { return Pose{vec(m.position), quat(m.orientation)}; }
inline Vec3 baseForce(const RodConfiguration& c) { return vec(c.base_wrench.force); }
inline Vec3 baseMoment(const RodConfiguration& c) { return vec(c.base_wrench.torque); }
inline helix_rod::core::ChartPoint chart(const RodConfiguration& c) {
  return helix_rod::core::chartPoint(rod(), baseForce(c), baseMoment(c));
}
inline Pose tipPose(const Vec3& in_L, const Vec3& rotation = Vec3::Zero()) {
  return helix_rod::core::manipulation_testing::tipPose(length(), in_L, rotation);
}

inline geometry_msgs::Pose poseMsg(const Pose& p) {
  geometry_msgs::Pose m;
  m.position.x = p.position.x();
  m.position.y = p.position.y();
  m.position.z = p.position.z();
  m.orientation.x = p.orientation.x();
  m.orientation.y = p.orientation.y();
  m.orientation.z = p.orientation.z();
  m.orientation.w = p.orientation.w();
  return m;
}

/// A nav_msgs/Path of @p tips in rod_base.
inline nav_msgs::Path pathMsg(const std::vector<Pose>& tips) {
  nav_msgs::Path path;
  path.header.frame_id = "rod_base";
  for (const Pose& t : tips) {
    geometry_msgs::PoseStamped ps;
    ps.header.frame_id = "rod_base";
    ps.pose = poseMsg(t);
    path.poses.push_back(ps);
  }
  return path;
}

/// The held configuration @p c, independently: its base wrench integrated by the Cosserat reference lands on
/// @p tip (1e-9 L, 1e-9 rad); with @p hessian, the discrete rod there (N = 40) is stable (positive definite) iff the
/// configuration says STABLE.
inline void expectHeldAt(const RodConfiguration& c, const Pose& tip, bool hessian, const std::string& what) {
  using namespace helix_rod::core::manipulation_testing;  // NOLINT
  const TipError e = cosseratTipError(rod(), baseForce(c), baseMoment(c), tip);
  ASSERT_TRUE(e.ok) << what;
  EXPECT_LT(e.position, 1e-9) << what;
  EXPECT_LT(e.frame, 1e-9) << what;
  if (!hessian) return;
  const double eig = discreteHeldMinEigenvalue(rod(), baseForce(c), baseMoment(c), 40);
  EXPECT_EQ(eig > 0.0, c.stability == RodConfiguration::STABLE)
      << what << ": least Hessian eigenvalue " << eig << ", verdict " << int(c.stability);
}

/// Feeds ~tip_pose and calls the services; collects ~configuration.
class ManipulationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    pose_pub_ = nh_.advertise<geometry_msgs::PoseStamped>("/helix_rod/tip_pose", 10);
    config_sub_ = nh_.subscribe<RodConfiguration>("/helix_rod/configuration", 200, [this](const auto& c) {
      std::lock_guard<std::mutex> l(mu_);
      configs_.push_back(*c);
    });
    diag_sub_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 100, [this](const auto& d) {
      std::lock_guard<std::mutex> l(mu_);
      for (const auto& st : d->status)
        if (st.level == diagnostic_msgs::DiagnosticStatus::WARN) warnings_.push_back(st.message);
    });
    preview_ = nh_.serviceClient<PreviewTipPath>("/helix_rod/preview_tip_path");
    plan_ = nh_.serviceClient<PlanTipPath>("/helix_rod/plan_tip_path");
    ASSERT_TRUE(preview_.waitForExistence(ros::Duration(30.0)));
    ASSERT_TRUE(plan_.waitForExistence(ros::Duration(30.0)));
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
    while (pose_pub_.getNumSubscribers() == 0 && ros::WallTime::now() < end) ros::WallDuration(0.01).sleep();
    ASSERT_GT(pose_pub_.getNumSubscribers(), 0u);
    ros::WallDuration(0.3).sleep();
  }

  // The callbacks write this fixture's members, which are destroyed before the subscribers (declared first): stop
  // them here (shutdown() waits for a callback in flight). Without it, a /diagnostics message arriving while the
  // fixture was torn down wrote freed memory (test_grip died with SIGSEGV on CI between two tests).
  void TearDown() override {
    config_sub_.shutdown();
    diag_sub_.shutdown();
  }
  /// ~tip_pose @p tip (base frame) and the node's answer (the configuration of the same stamp, within 20 s); with
  /// @p refusal, the node may refuse instead: then the /diagnostics warning it gives goes to @p refusal.
  bool hold(const Pose& tip, RodConfiguration* out, std::string* refusal = nullptr) {
    geometry_msgs::PoseStamped m;
    m.header.stamp = ros::Time::now();
    m.pose = poseMsg(tip);
    std::size_t warned = 0;
    {
      std::lock_guard<std::mutex> l(mu_);
      warned = warnings_.size();
    }
    pose_pub_.publish(m);
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(20.0);
    while (ros::WallTime::now() < end) {
      {
        std::lock_guard<std::mutex> l(mu_);
        for (const RodConfiguration& c : configs_)
          if (c.header.stamp == m.header.stamp) {
            *out = c;
            return true;
          }
        if (refusal && warnings_.size() > warned) {
          *refusal = warnings_[warned];
          return false;
        }
      }
      ros::WallDuration(0.005).sleep();
    }
    return false;
  }

  /// The node back to the straight rod (a tip at (L, 0, 0) with the base's orientation).
  void straighten() {
    RodConfiguration c;
    ASSERT_TRUE(hold(Pose{Vec3(length(), 0.0, 0.0), Quat::Identity()}, &c));
    EXPECT_EQ(c.status, RodConfiguration::STRAIGHT) << c.message;
  }

  PreviewTipPath::Response preview(const std::vector<Pose>& tips, bool from_straight, bool publish = false) {
    PreviewTipPath srv;
    srv.request.path = pathMsg(tips);
    srv.request.from_straight = from_straight;
    srv.request.min_margin = 1e-3;
    srv.request.publish = publish;
    EXPECT_TRUE(preview_.call(srv)) << "~preview_tip_path call failed";
    return srv.response;
  }

  PlanTipPath::Response plan(const Pose& goal, bool from_straight, double min_margin = 1e-3) {
    PlanTipPath srv;
    srv.request.goal.header.frame_id = "rod_base";
    srv.request.goal.pose = poseMsg(goal);
    srv.request.from_straight = from_straight;
    srv.request.min_margin = min_margin;
    srv.request.timeout = 20.0;
    EXPECT_TRUE(plan_.call(srv)) << "~plan_tip_path call failed";
    return srv.response;
  }

  /// The poses of a response's path.
  static std::vector<Pose> poses(const nav_msgs::Path& p) {
    std::vector<Pose> out;
    for (const auto& ps : p.poses) out.push_back(pose(ps.pose));
    return out;
  }

  /// A plan, independently: every waypoint's equilibrium lands on its gripper pose (Cosserat, 1e-9 L), is STABLE
  /// with margin >= 1e-3 and so by the discrete Hessian (but the straight rod at distance L, where the discrete
  /// reduced problem does not apply), successive poses within one pose step (0.05 L, 0.1 rad), the last on @p goal
  /// to 1e-9 L; previewed by the node (from the straight rod or its held equilibrium) safe without a snap.
  void expectSafePlan(const PlanTipPath::Response& r, const Pose& goal, bool from_straight) {
    ASSERT_TRUE(r.success) << r.failure << ": " << r.message;
    EXPECT_EQ(r.failure, "NONE");
    const std::vector<Pose> tips = poses(r.path);
    ASSERT_GE(tips.size(), 2u);
    ASSERT_EQ(r.configurations.size(), tips.size());
    ASSERT_GE(r.goal_index, 0);
    ASSERT_LT(r.goal_index, static_cast<int>(r.goal_configurations.size()));
    const double L = length();
    for (std::size_t i = 0; i < tips.size(); ++i) {
      const RodConfiguration& c = r.configurations[i];
      EXPECT_EQ(c.stability, RodConfiguration::STABLE) << "waypoint " << i;
      EXPECT_GE(c.stability_margin, 1e-3) << "waypoint " << i;
      const bool straight = i == 0 && from_straight;
      expectHeldAt(c, tips[i], !straight, "waypoint " + std::to_string(i));
      if (i > 0) {
        EXPECT_LE((tips[i].position - tips[i - 1].position).norm(), 0.05 * L * (1 + 1e-9)) << "step " << i;
        EXPECT_LE(tips[i].orientation.angularDistance(tips[i - 1].orientation), 0.1 * (1 + 1e-9)) << "step " << i;
      }
    }
    EXPECT_LT((tips.back().position - goal.position).norm(), 1e-9 * L);
    EXPECT_LT(tips.back().orientation.angularDistance(goal.orientation), 1e-9);
    const PreviewTipPath::Response pv = preview(tips, from_straight);
    ASSERT_TRUE(pv.success) << pv.message;
    EXPECT_TRUE(pv.safe) << pv.reason;
    EXPECT_TRUE(pv.snap_indices.empty());
    std::printf("[ plan ] %s: %zu gripper poses, goal %d of %zu, planning %.3f s, total %.3f s\n",
                r.direct ? "direct" : "OMPL", tips.size(), r.goal_index, r.goal_configurations.size(),
                r.planning_time, r.total_time);
  }

  /// Feeds @p tips through ~tip_pose: every answer is the preview's configuration of the same pose (the preview is
  /// what the node does), bit for bit in the base wrench; a pose the preview says the rod cannot take, the node
  /// refuses (no configuration; the warning says the same).
  void expectTheNodeDoesWhatThePreviewSaid(const std::vector<Pose>& tips, const PreviewTipPath::Response& pv) {
    ASSERT_EQ(pv.configurations.size(), tips.size());
    for (std::size_t i = 0; i < tips.size(); ++i) {
      RodConfiguration c;
      std::string refusal;
      const RodConfiguration& want = pv.configurations[i];
      const bool refused = want.status == RodConfiguration::NO_EQUILIBRIUM ||
                           want.status == RodConfiguration::INVALID_INPUT;
      const bool answered = hold(tips[i], &c, &refusal);
      ASSERT_EQ(answered, !refused) << "pose " << i << ": " << want.message << " / " << refusal;
      if (refused) {
        EXPECT_NE(refusal.find(want.status == RodConfiguration::NO_EQUILIBRIUM ? "NO_EQUILIBRIUM" : "INVALID_INPUT"),
                  std::string::npos)
            << refusal;
        continue;
      }
      EXPECT_EQ(baseForce(c), baseForce(want)) << "pose " << i;
      EXPECT_EQ(baseMoment(c), baseMoment(want)) << "pose " << i;
      EXPECT_EQ(c.snapped, want.snapped) << "pose " << i;
      EXPECT_EQ(c.stability, want.stability) << "pose " << i;
      EXPECT_EQ(c.stability_margin, want.stability_margin) << "pose " << i;
      EXPECT_EQ(c.status, want.status) << "pose " << i;
    }
  }

  ros::NodeHandle nh_;
  ros::Publisher pose_pub_;
  ros::Subscriber config_sub_, diag_sub_;
  ros::ServiceClient preview_, plan_;
  std::mutex mu_;
  std::vector<RodConfiguration> configs_;
  std::vector<std::string> warnings_;
};

}  // namespace manipulation_node
