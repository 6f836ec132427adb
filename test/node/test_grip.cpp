// rostest: following a gripper in tf (issue 18, ~grip_frame; test_grip.test: the steel rod, grip_frame "gripper").
// The test moves the gripper and the base in tf (world -> rod_base and world -> gripper, both moving); each pose the
// node holds is checked against the Cosserat integrator (the answer's base wrench integrated from the clamp lands on
// the gripper's pose relative to the base, 1e-9 L and 1e-9 rad) and the discrete rod's Hessian (stable), and
// against the core's own follower fed the same relative poses (the continuation from the last held equilibrium). A
// gripper still relative to the base (both moving together) publishes nothing; a lookup that fails (an unknown
// frame, set live) keeps the rod and is reported on /diagnostics; a taut pull keeps the rod at its last
// equilibrium with INVALID_INPUT and the reason, and the node follows again when the gripper comes back.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <tf2_ros/transform_broadcaster.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "helix_rod/RodConfiguration.h"
#include "helix_rod/follow/rod_follower.h"
#include "helix_rod/params/node_parameters.h"
#include "helix_rod/reference/cosserat.h"
#include "helix_rod/reference/discrete_rod.h"
#include "helix_rod/reference/shooting.h"

namespace {

using helix_rod::RodConfiguration;
using helix_rod::core::Pose;
using helix_rod::core::Quat;
using helix_rod::core::Vec3;

/// The node's rod (test_grip.test): steel, d = 2 mm, L = 0.5 m.
helix_rod::core::RodParameters steel() {
  helix_rod::core::RodParameters p;
  p.youngs_modulus = 2e11;
  p.poisson_ratio = 0.3;
  p.diameter = 0.002;
  p.length = 0.5;
  return p;
}
const helix_rod::core::RodParameters kRod = steel();
const helix_rod::core::Stiffness kStiff = helix_rod::core::stiffness(kRod);
const double L = kRod.length;

Vec3 vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
Vec3 vec(const geometry_msgs::Point& v) { return {v.x, v.y, v.z}; }
Quat quat(const geometry_msgs::Quaternion& q) { return Quat(q.w, q.x, q.y, q.z); }
Pose pose(const geometry_msgs::Pose& m) { return Pose{vec(m.position), quat(m.orientation)}; }
Pose compose(const Pose& a, const Pose& b) {
  return Pose{a.position + a.orientation * b.position, (a.orientation * b.orientation).normalized()};
}
Pose tipPose(const Vec3& in_L, const Vec3& rotation = Vec3::Zero()) {
  Pose p;
  p.position = in_L * L;
  if (rotation.norm() > 0.0) p.orientation = Quat(Eigen::AngleAxisd(rotation.norm(), rotation.normalized()));
  return p;
}

/// The Cosserat integration of the answer's base wrench from the clamp: position error / L and frame error [rad]
/// against @p tip.
void expectIntegratedTip(const RodConfiguration& c, const Pose& tip, const std::string& what) {
  const helix_rod::core::CosseratResult r = helix_rod::core::integrateCosserat(
      kStiff, helix_rod::core::clampBaseState(vec(c.base_wrench.force), vec(c.base_wrench.torque)), 0.0, L, 2);
  ASSERT_TRUE(r.ok) << r.message;
  const helix_rod::core::CosseratState& s = r.states.back();
  Eigen::Matrix3d R;  // material frame: x = d3, y = d1, z = d2
  R.col(0) = s.D.col(2);
  R.col(1) = s.D.col(0);
  R.col(2) = s.D.col(1);
  EXPECT_LT((s.r - tip.position).norm() / L, 1e-9) << what;
  EXPECT_LT(Quat(R).angularDistance(tip.orientation), 1e-9) << what;
}

/// The discrete rod (N = 40) set up from the Cosserat integration of the answer and solved: its Hessian's least
/// eigenvalue (> 0: stable).
double discreteMinEigenvalue(const RodConfiguration& c) {
  const std::size_t N = 40;
  const helix_rod::core::CosseratResult r = helix_rod::core::integrateCosserat(
      kStiff, helix_rod::core::clampBaseState(vec(c.base_wrench.force), vec(c.base_wrench.torque)), 0.0, L, N + 1);
  EXPECT_TRUE(r.ok) << r.message;
  helix_rod::core::HeldDiscreteRod held = helix_rod::core::heldDiscreteRodFrom(kStiff, L, r.states);
  helix_rod::core::DiscreteRodOptions o;
  o.tolerance = 1e-10;
  const helix_rod::core::DiscreteRodResult solved = held.solve(o);
  EXPECT_TRUE(solved.converged) << solved.message;
  return held.hessian().min_eigenvalue;
}

/// world -> rod_base and world -> gripper, re-sent at 20 Hz with the current time (both with the same stamp, as one
/// robot's tf would), until changed.
class Frames {
 public:
  Frames() : thread_([this] { loop(); }) {}
  ~Frames() {
    stop_ = true;
    thread_.join();
  }
  /// Both frames in world; returns the stamp of the first send.
  ros::Time set(const Pose& base, const Pose& gripper) {
    std::lock_guard<std::mutex> lock(mu_);
    base_ = base;
    gripper_ = gripper;
    have_ = true;
    return sendLocked();
  }

 private:
  ros::Time sendLocked() {
    std::vector<geometry_msgs::TransformStamped> ts(2);
    const ros::Time now = ros::Time::now();
    const Pose* poses[2] = {&base_, &gripper_};
    const char* child[2] = {"rod_base", "gripper"};
    for (int i = 0; i < 2; ++i) {
      ts[i].header.stamp = now;
      ts[i].header.frame_id = "world";
      ts[i].child_frame_id = child[i];
      ts[i].transform.translation.x = poses[i]->position.x();
      ts[i].transform.translation.y = poses[i]->position.y();
      ts[i].transform.translation.z = poses[i]->position.z();
      ts[i].transform.rotation.x = poses[i]->orientation.x();
      ts[i].transform.rotation.y = poses[i]->orientation.y();
      ts[i].transform.rotation.z = poses[i]->orientation.z();
      ts[i].transform.rotation.w = poses[i]->orientation.w();
    }
    br_.sendTransform(ts);
    return now;
  }
  void loop() {
    while (!stop_ && ros::ok()) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (have_) sendLocked();
      }
      ros::WallDuration(0.05).sleep();
    }
  }
  tf2_ros::TransformBroadcaster br_;
  std::mutex mu_;
  Pose base_, gripper_;
  bool have_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class GripTest : public ::testing::Test {
 protected:
  void SetUp() override {
    config_sub_ = nh_.subscribe<RodConfiguration>("/helix_rod/configuration", 100, [this](const auto& c) {
      std::lock_guard<std::mutex> lock(mu_);
      configs_.push_back(*c);
      cv_.notify_all();
    });
    diag_sub_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 100, [this](const auto& d) {
      std::lock_guard<std::mutex> lock(mu_);
      for (const auto& s : d->status) diags_.push_back(s);
      cv_.notify_all();
    });
    // Connected before the test acts: /diagnostics is not latched, so a WARN the node sends before this
    // subscriber's connection is up is lost (the configuration is latched and would arrive anyway). Seen under
    // ASan on CI: the taut pull's refusal reached the test, its WARN did not.
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(30.0);
    while ((config_sub_.getNumPublishers() == 0 || diag_sub_.getNumPublishers() == 0) && ros::WallTime::now() < end)
      ros::WallDuration(0.02).sleep();
    ASSERT_GT(diag_sub_.getNumPublishers(), 0u) << "not connected to the node's /diagnostics";
    ASSERT_GT(config_sub_.getNumPublishers(), 0u) << "not connected to the node's configuration";
  }
  // The callbacks write this fixture's members, which are destroyed before the subscribers (declared first): stop
  // them here (shutdown() waits for a callback in flight). Without it, a /diagnostics message arriving while the
  // fixture was torn down wrote freed memory (test_grip died with SIGSEGV on CI between two tests).
  void TearDown() override {
    config_sub_.shutdown();
    diag_sub_.shutdown();
  }
  std::size_t configCount() {
    std::lock_guard<std::mutex> lock(mu_);
    return configs_.size();
  }
  /// The first configuration after @p since whose tip is @p tip (1e-9 L, 1e-9 rad), within @p timeout s.
  bool waitHeld(const Pose& tip, std::size_t since, RodConfiguration* out, double timeout = 20.0) {
    return waitFor(since, timeout, out, [&](const RodConfiguration& c) {
      return (vec(c.tip_pose.position) - tip.position).norm() <= 1e-9 * L &&
             quat(c.tip_pose.orientation).angularDistance(tip.orientation) <= 1e-9;
    });
  }
  template <class Pred>
  bool waitFor(std::size_t since, double timeout, RodConfiguration* out, Pred pred) {
    std::unique_lock<std::mutex> lock(mu_);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    for (;;) {
      for (std::size_t i = since; i < configs_.size(); ++i)
        if (pred(configs_[i])) {
          *out = configs_[i];
          return true;
        }
      if (cv_.wait_until(lock, end) == std::cv_status::timeout) return false;
    }
  }
  /// A WARN on /diagnostics after @p since containing @p text, within @p timeout s.
  bool waitWarning(std::size_t since, const std::string& text, double timeout = 20.0) {
    std::unique_lock<std::mutex> lock(mu_);
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    for (;;) {
      for (std::size_t i = since; i < diags_.size(); ++i)
        if (diags_[i].level == diagnostic_msgs::DiagnosticStatus::WARN &&
            diags_[i].message.find(text) != std::string::npos)
          return true;
      if (cv_.wait_until(lock, end) == std::cv_status::timeout) return false;
    }
  }
  std::size_t diagCount() {
    std::lock_guard<std::mutex> lock(mu_);
    return diags_.size();
  }
  static bool setGripFrame(const std::string& frame) {
    dynamic_reconfigure::Reconfigure srv;
    dynamic_reconfigure::StrParameter s;
    s.name = "grip_frame";
    s.value = frame;
    srv.request.config.strs.push_back(s);
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (ros::service::call("/helix_rod/set_parameters", srv)) return true;
      ros::WallDuration(0.3).sleep();
    }
    return false;
  }

  ros::NodeHandle nh_;
  ros::Subscriber config_sub_, diag_sub_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<RodConfiguration> configs_;
  std::vector<diagnostic_msgs::DiagnosticStatus> diags_;
};

Frames* frames = nullptr;

/// The base moving in world (a robot's other arm): at step k.
Pose movingBase(int k) {
  return Pose{Vec3(0.01 * k, -0.005 * k, 0.2 + 0.002 * k), Quat(Eigen::AngleAxisd(0.05 * k, Vec3(0.2, 0.3, 1.0).normalized()))};
}

/// The gripper's pose relative to the base at step k: a 3-D move with a turning frame.
Pose gripperInBase(int k) {
  return tipPose(Vec3(0.75 - 0.01 * k, 0.2 + 0.01 * k, 0.1 - 0.005 * k), Vec3(0.02 * k, -0.03 * k, 0.3 + 0.04 * k));
}

TEST_F(GripTest, TheRodFollowsAGripperMovingInTfWhileTheBaseMovesToo) {
  helix_rod::core::NodeParameters np;
  np.rod = kRod;
  helix_rod::core::RodFollower core(kRod,
                                    helix_rod::core::followerOptions(np));  // the core fed the same relative poses
  const int K = 10;
  for (int k = 0; k <= K; ++k) {
    const Pose rel = gripperInBase(k);
    const std::size_t since = configCount();
    const ros::Time stamp = frames->set(movingBase(k), compose(movingBase(k), rel));
    RodConfiguration c;
    ASSERT_TRUE(waitHeld(rel, since, &c)) << "step " << k << ": the node did not hold the gripper's pose";
    EXPECT_EQ(c.boundary, RodConfiguration::BOUNDARY_BOTH_CLAMPED);
    EXPECT_EQ(c.header.frame_id, "rod_base");
    EXPECT_GE(c.header.stamp, stamp) << "stamped with the transforms' common time";
    EXPECT_FALSE(c.snapped) << "step " << k;
    expectIntegratedTip(c, rel, "step " + std::to_string(k));
    // The core's follower continued along the same poses (the node's tip is the looked-up pose, to rounding).
    const helix_rod::core::FollowOutcome o = core.follow(helix_rod::core::Load::tipPose(pose(c.tip_pose)));
    ASSERT_TRUE(o.ok) << o.error;
    const double scale = kStiff.A / L;
    EXPECT_LT((vec(c.base_wrench.torque) - o.report.base_moment).norm(), 1e-7 * scale) << "step " << k;
    EXPECT_LT((vec(c.base_wrench.force) - o.report.base_force).norm(), 1e-7 * scale / L) << "step " << k;
    EXPECT_EQ(c.stability, static_cast<uint8_t>(o.report.stability));
    if (k == 0 || k == K) {
      EXPECT_EQ(c.stability, RodConfiguration::STABLE);
      EXPECT_GT(discreteMinEigenvalue(c), 0.0) << "step " << k;
    }
  }
  // Both ends moving together: the gripper is still relative to the base, nothing new is published.
  const Pose rel = gripperInBase(K);
  const std::size_t since = configCount();
  for (int j = 1; j <= 6; ++j) {
    const Pose base = movingBase(K + j);
    frames->set(base, compose(base, rel));
    ros::WallDuration(0.15).sleep();
  }
  EXPECT_EQ(configCount(), since) << "a gripper still relative to the base re-solved";
}

TEST_F(GripTest, ALookupThatFailsKeepsTheRodAndIsReported) {
  const Pose base = movingBase(10), rel = gripperInBase(10);
  frames->set(base, compose(base, rel));
  // Let the node finish what it follows (on a loaded machine it may still be answering earlier poses): no new
  // configuration for 0.5 s, at most 10 s.
  for (int i = 0; i < 20; ++i) {
    const std::size_t n = configCount();
    ros::WallDuration(0.5).sleep();
    if (configCount() == n) break;
  }
  const auto latched = ros::topic::waitForMessage<RodConfiguration>("/helix_rod/configuration", nh_, ros::Duration(10));
  ASSERT_TRUE(latched != nullptr);
  // The latched configuration reaches this fixture's own subscriber too (asynchronously): counted before `since`.
  RodConfiguration mine;
  ASSERT_TRUE(waitFor(0, 10.0, &mine,
                      [&](const RodConfiguration& c) { return c.header.stamp == latched->header.stamp; }));
  const std::size_t since = configCount(), dsince = diagCount();
  ASSERT_TRUE(setGripFrame("no_such_gripper"));
  EXPECT_TRUE(waitWarning(dsince, "no_such_gripper")) << "no warning on /diagnostics for the failed lookup";
  ros::WallDuration(0.5).sleep();
  // No new configuration: anything received since is the latched one again.
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (std::size_t i = since; i < configs_.size(); ++i)
      EXPECT_EQ(configs_[i].header.stamp, latched->header.stamp) << "a failed lookup published a configuration";
  }
  const auto still = ros::topic::waitForMessage<RodConfiguration>("/helix_rod/configuration", nh_, ros::Duration(10));
  ASSERT_TRUE(still != nullptr);
  EXPECT_EQ(still->header.stamp, latched->header.stamp);
  // The gripper again: its (unchanged) pose is taken up again, continued from the same equilibrium.
  ASSERT_TRUE(setGripFrame("gripper"));
  const Pose next = tipPose(Vec3(0.66, 0.29, 0.06), Vec3(0.2, -0.3, 0.72));
  frames->set(base, compose(base, next));
  RodConfiguration c;
  ASSERT_TRUE(waitHeld(next, since, &c));
  expectIntegratedTip(c, next, "after the lookup failure");
  EXPECT_LT((vec(c.base_wrench.torque) - vec(latched->base_wrench.torque)).norm() * L / kStiff.A, 0.5)
      << "not continued from the kept equilibrium";
}

TEST_F(GripTest, ATautPullKeepsTheLastEquilibriumAndSaysWhy) {
  const Pose base = movingBase(10);
  const Pose inside = tipPose(Vec3(0.7, 0.25, 0.05), Vec3(0.1, -0.2, 0.6));
  std::size_t since = configCount();
  frames->set(base, compose(base, inside));
  RodConfiguration held;
  ASSERT_TRUE(waitHeld(inside, since, &held));
  // Pulled beyond the rod's length.
  const Pose taut = tipPose(Vec3(1.04, 0.2, 0.0), Vec3(0.1, -0.2, 0.6));
  since = configCount();
  const std::size_t dsince = diagCount();
  frames->set(base, compose(base, taut));
  RodConfiguration refused;
  ASSERT_TRUE(waitFor(since, 20.0, &refused, [](const RodConfiguration& c) {
    return c.status == RodConfiguration::INVALID_INPUT;
  })) << "no INVALID_INPUT configuration for the taut pull";
  EXPECT_NE(refused.message.find("the gripper has pulled the rod taut"), std::string::npos) << refused.message;
  // The rod shown is the last equilibrium: the same base wrench and tip, bit for bit.
  EXPECT_EQ(vec(refused.base_wrench.force), vec(held.base_wrench.force));
  EXPECT_EQ(vec(refused.base_wrench.torque), vec(held.base_wrench.torque));
  EXPECT_EQ(vec(refused.tip_pose.position), vec(held.tip_pose.position));
  EXPECT_TRUE(waitWarning(dsince, "taut"));
  // Back within reach: the node follows again, continued from the kept equilibrium.
  const Pose back = tipPose(Vec3(0.72, 0.24, 0.05), Vec3(0.1, -0.2, 0.62));
  since = configCount();
  frames->set(base, compose(base, back));
  RodConfiguration c;
  ASSERT_TRUE(waitHeld(back, since, &c));
  EXPECT_NE(c.status, RodConfiguration::INVALID_INPUT);
  expectIntegratedTip(c, back, "back within reach");
  EXPECT_LT((vec(c.base_wrench.torque) - vec(held.base_wrench.torque)).norm() * L / kStiff.A, 0.5);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_grip");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  int rc = 1;
  {
    Frames f;
    frames = &f;
    rc = RUN_ALL_TESTS();
    frames = nullptr;
  }
  ros::shutdown();
  return rc;
}
