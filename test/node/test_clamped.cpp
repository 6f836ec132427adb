// rostest: the clamped rod (issue 9) through the service and the node (test_clamped.test: a node with
// ~boundary clamped). Each service mode against an independent check — the Cosserat integrator started from the
// answer's base wrench, the chart fed back (BASE_WRENCH), the tip moment m(L) = m(0) - r(L) x n against the load,
// the helices of the free rod (WRENCH) clamped at their base pose; the node under a short wrench ramp (continuity,
// latched outputs, tf) and a tip pose given in another tf frame; bad input keeps the last good state.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "verdict_checks.h"
#include "helix_rod/RodConfiguration.h"
#include "helix_rod/SolveRod.h"
#include "helix_rod/reference/cosserat.h"

namespace {

using helix_rod::RodConfiguration;
using helix_rod::SolveRod;
using helix_rod::core::Quat;
using helix_rod::core::Vec3;

// The node's rod: its built-in defaults (the paper's Table 1), A = E pi d^4/64, C = A/(1 + nu).
const helix_rod::core::RodParameters kRod{};
const helix_rod::core::Stiffness kStiff = helix_rod::core::stiffness(kRod);
const double L = kRod.length;

// The frame a gripper reports the tip pose in: rod_base -> gripper, a translation and a rotation.
const Vec3 kGripperT(0.012, -0.02, 0.007);
const Quat kGripperQ(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));

Vec3 vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
Vec3 vec(const geometry_msgs::Point& v) { return {v.x, v.y, v.z}; }
Quat quat(const geometry_msgs::Quaternion& q) { return Quat(q.w, q.x, q.y, q.z); }
double angle(const Quat& a, const Quat& b) { return a.angularDistance(b); }

geometry_msgs::Pose poseMsg(const Vec3& p, const Quat& q) {
  geometry_msgs::Pose m;
  m.position.x = p.x();
  m.position.y = p.y();
  m.position.z = p.z();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  m.orientation.w = q.w();
  return m;
}

geometry_msgs::WrenchStamped wrenchMsg(const Vec3& f, const Vec3& m, const std::string& frame = "") {
  geometry_msgs::WrenchStamped w;
  w.header.stamp = ros::Time::now();
  w.header.frame_id = frame;
  w.wrench.force.x = f.x();
  w.wrench.force.y = f.y();
  w.wrench.force.z = f.z();
  w.wrench.torque.x = m.x();
  w.wrench.torque.y = m.y();
  w.wrench.torque.z = m.z();
  return w;
}

Vec3 baseForce(const RodConfiguration& c) { return vec(c.base_wrench.force); }
Vec3 baseMoment(const RodConfiguration& c) { return vec(c.base_wrench.torque); }
/// The tip moment of an answer from its own fields: m(L) = m(0) - r(L) x n.
Vec3 tipMoment(const RodConfiguration& c) {
  return baseMoment(c) - vec(c.tip_pose.position).cross(baseForce(c));
}

/// The Cosserat integrator (reference/cosserat.h) from the clamp (r = 0, D = I, the answer's base wrench) to L,
/// at @p n points.
helix_rod::core::CosseratResult integrateFromBase(const RodConfiguration& c, std::size_t n = 2) {
  helix_rod::core::CosseratState st;  // the clamp: d1 = y, d2 = z, d3 = x
  st.D.col(0) = Vec3::UnitY();
  st.D.col(1) = Vec3::UnitZ();
  st.D.col(2) = Vec3::UnitX();
  st.n = baseForce(c);
  st.m = baseMoment(c);
  return helix_rod::core::integrateCosserat(kStiff, st, 0.0, L, n);
}

/// Material frame (x = d3, y = d1, z = d2) of a Cosserat state.
Quat materialFrame(const helix_rod::core::CosseratState& s) {
  Eigen::Matrix3d R;
  R.col(0) = s.D.col(2);
  R.col(1) = s.D.col(0);
  R.col(2) = s.D.col(1);
  return Quat(R);
}

/// The integrated tip against the answer's tip pose: position error [units of L] and frame error [rad].
void expectIntegratedTip(const RodConfiguration& c, double tol, const std::string& what) {
  const auto res = integrateFromBase(c);
  ASSERT_TRUE(res.ok) << res.message;
  const auto& tip = res.states.back();
  EXPECT_LT((tip.r - vec(c.tip_pose.position)).norm() / L, tol) << what;
  EXPECT_LT(angle(materialFrame(tip), quat(c.tip_pose.orientation)), tol) << what;
}

bool call(ros::ServiceClient& client, SolveRod& srv) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (client.call(srv)) return true;
    std::fprintf(stderr, "[test_clamped] ~solve call failed (transport), retrying\n");
    ros::WallDuration(0.2).sleep();
  }
  return false;
}

void expectDistinct(const std::vector<RodConfiguration>& b) {
  for (std::size_t i = 0; i < b.size(); ++i)
    for (std::size_t j = i + 1; j < b.size(); ++j) {
      const double d = std::max((baseForce(b[i]) - baseForce(b[j])).norm() * L * L / kStiff.A,
                                (baseMoment(b[i]) - baseMoment(b[j])).norm() * L / kStiff.A);
      EXPECT_GT(d, 1e-6) << "branches " << i << " and " << j << " are the same equilibrium";
    }
}

// A 3-D dead load: F L^2/A ~ 1, M L/A ~ 0.6.
const Vec3 kF(-20.0, 60.0, -40.0), kM(1.5, -0.8, 1.0);

struct Inbox {
  std::mutex mu;
  std::vector<RodConfiguration> configs;
  int paths = 0, markers = 0, diags = 0;
  nav_msgs::Path path;
  visualization_msgs::MarkerArray marker;
  std::string diag;
};
Inbox inbox;

void onConfig(const RodConfiguration::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mu);
  inbox.configs.push_back(*m);
}
void onPath(const nav_msgs::Path::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mu);
  inbox.path = *m;
  ++inbox.paths;
}
void onMarkers(const visualization_msgs::MarkerArray::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mu);
  inbox.marker = *m;
  ++inbox.markers;
}
void onDiag(const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
  for (const auto& s : m->status)
    if (s.hardware_id == "helix_rod" && s.level != diagnostic_msgs::DiagnosticStatus::OK) {
      std::lock_guard<std::mutex> l(inbox.mu);
      inbox.diag = s.message;
      ++inbox.diags;
    }
}

class ClampedTest : public ::testing::Test {
 protected:
  void SetUp() override {
    wrench_pub_ = nh_.advertise<geometry_msgs::WrenchStamped>("/helix_rod/wrench", 10);
    pose_pub_ = nh_.advertise<geometry_msgs::PoseStamped>("/helix_rod/tip_pose", 10);
    subs_.push_back(nh_.subscribe("/helix_rod/configuration", 100, onConfig));
    subs_.push_back(nh_.subscribe("/helix_rod/centerline", 10, onPath));
    subs_.push_back(nh_.subscribe("/helix_rod/markers", 10, onMarkers));
    subs_.push_back(nh_.subscribe("/diagnostics", 100, onDiag));
    client_ = nh_.serviceClient<SolveRod>("/helix_rod/solve");
    ASSERT_TRUE(client_.waitForExistence(ros::Duration(30.0)));
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
    while ((wrench_pub_.getNumSubscribers() == 0 || pose_pub_.getNumSubscribers() == 0) &&
           ros::WallTime::now() < end)
      ros::WallDuration(0.01).sleep();
    ASSERT_GT(wrench_pub_.getNumSubscribers(), 0u);
    ASSERT_GT(pose_pub_.getNumSubscribers(), 0u);
    ros::WallDuration(0.3).sleep();
  }

  /// The configuration the node published for the input stamped @p stamp (waits up to 10 s).
  bool answer(const ros::Time& stamp, RodConfiguration* out, double timeout = 10.0) {
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout);
    while (ros::WallTime::now() < end) {
      {
        std::lock_guard<std::mutex> l(inbox.mu);
        for (const auto& c : inbox.configs)
          if (c.header.stamp == stamp) {
            *out = c;
            return true;
          }
      }
      ros::WallDuration(0.005).sleep();
    }
    return false;
  }

  int count(int Inbox::*field) {
    std::lock_guard<std::mutex> l(inbox.mu);
    return inbox.*field;
  }
  std::size_t configCount() {
    std::lock_guard<std::mutex> l(inbox.mu);
    return inbox.configs.size();
  }

  /// Publishes @p pose (in @p frame) on ~tip_pose; the stamp it carries.
  ros::Time publishPose(const geometry_msgs::Pose& pose, const std::string& frame = "") {
    geometry_msgs::PoseStamped m;
    m.header.stamp = ros::Time::now();
    m.header.frame_id = frame;
    m.pose = pose;
    pose_pub_.publish(m);
    return m.header.stamp;
  }

  /// Publishes a bad input and expects a diagnostics warning containing @p word, and no new configuration.
  template <class Publish>
  void expectRejected(Publish publish, const std::string& word) {
    const int d0 = count(&Inbox::diags);
    const std::size_t c0 = configCount();
    publish();
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
    while (count(&Inbox::diags) == d0 && ros::WallTime::now() < end) ros::WallDuration(0.005).sleep();
    ASSERT_GT(count(&Inbox::diags), d0) << "no diagnostics for " << word;
    std::lock_guard<std::mutex> l(inbox.mu);
    EXPECT_NE(inbox.diag.find(word), std::string::npos) << inbox.diag;
    EXPECT_EQ(inbox.configs.size(), c0) << "a rejected input published a configuration (" << word << ")";
  }

  ros::NodeHandle nh_;
  ros::Publisher wrench_pub_, pose_pub_;
  std::vector<ros::Subscriber> subs_;
  ros::ServiceClient client_;
};

// The node's first held pose from the straight rod, the tip pushed in with a lateral offset: the rod buckles at once
// into the first clamped-clamped mode, whose shapes lie on a near-circle about the base axis; the stable ones are
// bent across the plane of the offset. The quasi-static rod takes that shape and follows it to the pose without a
// snap (test_clamped_pose.cpp: PushedInWithALateralOffsetTheRodTakesTheStableBucklingWithoutAFold). Until 2026-12-25
// the continuation followed an arbitrary member of the near-circle, "folded" early and reported a snap that the rod
// does not make. The node publishes the continued equilibrium (STABLE, not snapped), which holds the target pose;
// the service answers the same and lists every equilibrium once.
// (First of the tip-pose tests: the node has no both-ends equilibrium yet, so it starts from the straight rod.)
TEST_F(ClampedTest, TheFirstHeldPosePushedInWithAnOffsetContinuesWithoutASnap) {
  const geometry_msgs::Pose pose = poseMsg(Vec3(0.9, 0.2, 0.0) * L, Quat::Identity());
  const std::size_t c0 = configCount();
  publishPose(pose);
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(20.0);
  while (configCount() == c0 && ros::WallTime::now() < end) ros::WallDuration(0.005).sleep();
  ASSERT_GT(configCount(), c0) << "no configuration for the first held pose";
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    const RodConfiguration& c = inbox.configs.back();
    EXPECT_FALSE(c.snapped) << c.message;
    EXPECT_FALSE(c.branch_lost) << c.message;
    EXPECT_EQ(c.stability, RodConfiguration::STABLE) << c.stability_note;
    EXPECT_NE(c.message.find("continued from the straight pose"), std::string::npos) << c.message;
    expectIntegratedTip(c, 1e-9, "the continued equilibrium");
  }
  SolveRod srv;
  srv.request.mode = SolveRod::Request::CLAMPED_POSE;
  srv.request.tip_pose = pose;
  ASSERT_TRUE(call(client_, srv));
  EXPECT_TRUE(srv.response.success) << srv.response.message;
  EXPECT_FALSE(srv.response.configuration.snapped) << srv.response.message;
  EXPECT_EQ(srv.response.configuration.stability, RodConfiguration::STABLE);
  expectIntegratedTip(srv.response.configuration, 1e-9, "the service's equilibrium");
  // Every equilibrium listed holds the target, each once, each with a verdict.
  EXPECT_FALSE(srv.response.branches.empty());
  for (const auto& b : srv.response.branches) {
    expectIntegratedTip(b, 1e-9, "equilibrium at the target");
    verdict_checks::expectVerdict(b, "branch at the target");
  }
  expectDistinct(srv.response.branches);
}

// CLAMPED_WRENCH: the answer's tip moment m(L) = m(0) - r(L) x n is the load; the Cosserat integrator from its base
// wrench ends at its tip pose; BASE_WRENCH of its base wrench reproduces it; every other equilibrium listed holds
// the same load and is distinct; the same load given in a rotated frame gives the same rod.
TEST_F(ClampedTest, ServiceClampedWrench) {
  SolveRod srv;
  srv.request.mode = SolveRod::Request::CLAMPED_WRENCH;
  srv.request.wrench = wrenchMsg(kF, kM);
  srv.request.samples = 41;
  ASSERT_TRUE(call(client_, srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  const RodConfiguration& c = srv.response.configuration;
  EXPECT_EQ(c.boundary, RodConfiguration::BOUNDARY_CLAMPED);
  EXPECT_EQ(c.status, RodConfiguration::GENERAL) << c.message;
  EXPECT_EQ(c.header.frame_id, "rod_base");
  EXPECT_EQ(c.method, "direct");
  verdict_checks::expectVerdict(c, "CLAMPED_WRENCH");
  EXPECT_NE(c.stability_note.find("cantilever"), std::string::npos) << c.stability_note;
  EXPECT_GT(c.solve_time, 0.0);
  EXPECT_GE(c.pipeline_time, c.solve_time);
  EXPECT_GT(c.iterations, 0u);
  EXPECT_LT(c.residual, 1e-12);
  const double scale = kM.norm() + kF.norm() * L;
  EXPECT_LT((baseForce(c) - kF).norm(), 1e-12 * kF.norm());
  EXPECT_LT((tipMoment(c) - kM).norm(), 1e-12 * scale);
  // The central axis and the constants' scalars of the wrench.
  const Vec3 n = baseForce(c), m0 = baseMoment(c), k = n.normalized();
  EXPECT_LT((vec(c.axis_direction) - k).norm(), 1e-15);
  EXPECT_LT((vec(c.axis_point) - n.cross(m0) / n.squaredNorm()).norm(), 1e-15);
  EXPECT_NEAR(c.axial_force, n.norm(), 1e-12 * n.norm());
  EXPECT_NEAR(c.axial_moment, m0.dot(k), 1e-12 * m0.norm());
  EXPECT_NEAR(c.p, 2.0 * n.norm() / kStiff.A, 1e-12 * c.p);
  EXPECT_EQ(c.roots.size(), 3u);
  EXPECT_GT(c.energy, 0.0);
  EXPECT_EQ(c.radius, 0.0);  // helix fields only for an exact helix
  // Against the Cosserat integrator: the tip and the whole centerline (41 samples of the Path).
  const auto res = integrateFromBase(c, 41);
  ASSERT_TRUE(res.ok);
  ASSERT_EQ(srv.response.centerline.poses.size(), 41u);
  double worst = 0.0, worst_frame = 0.0;
  for (std::size_t i = 0; i < 41; ++i) {
    const auto& p = srv.response.centerline.poses[i].pose;
    worst = std::max(worst, (res.states[i].r - vec(p.position)).norm() / L);
    worst_frame = std::max(worst_frame, angle(materialFrame(res.states[i]), quat(p.orientation)));
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_LT(worst_frame, 1e-10);
  EXPECT_LT((res.states.back().r - vec(c.tip_pose.position)).norm() / L, 1e-10);
  // The largest curvature bounds the integrated one: |m_perp|/A along the rod.
  double kappa = 0.0;
  for (const auto& s : res.states) kappa = std::max(kappa, (s.m - s.m.dot(s.D.col(2)) * s.D.col(2)).norm() / kStiff.A);
  EXPECT_GE(c.curvature, kappa * (1 - 1e-9));
  EXPECT_NEAR(c.bending_strain, 0.5 * c.curvature * kRod.diameter, 1e-15);
  // n . t along the rod decides tension.
  bool tension = true;
  for (const auto& s : res.states) tension = tension && n.dot(s.D.col(2)) > 0.0;
  EXPECT_EQ(c.tension, tension);
  // Every listed equilibrium: the first is the selected one; each holds the load, its integrated tip is its own.
  const auto& br = srv.response.branches;
  ASSERT_GE(br.size(), 1u);
  EXPECT_EQ(br.front().tip_pose, c.tip_pose);
  for (std::size_t i = 0; i < br.size(); ++i) {
    EXPECT_EQ(br[i].branch_index, i);
    EXPECT_EQ(br[i].branch_count, br.size());
    EXPECT_LT((tipMoment(br[i]) - kM).norm(), 1e-10 * scale) << "branch " << i;
    expectIntegratedTip(br[i], 1e-9, "branch " + std::to_string(i));
  }
  expectDistinct(br);
  // BASE_WRENCH of the answer's base wrench: the same rod, no solve.
  SolveRod chart;
  chart.request.mode = SolveRod::Request::BASE_WRENCH;
  chart.request.base_wrench = c.base_wrench;
  chart.request.boundary = SolveRod::Request::BOUNDARY_CLAMPED;
  ASSERT_TRUE(call(client_, chart));
  ASSERT_TRUE(chart.response.success) << chart.response.message;
  const RodConfiguration& b = chart.response.configuration;
  EXPECT_EQ(b.boundary, RodConfiguration::BOUNDARY_CLAMPED);
  EXPECT_EQ(chart.response.branches.size(), 1u);
  EXPECT_LT((vec(b.tip_pose.position) - vec(c.tip_pose.position)).norm() / L, 1e-13);
  EXPECT_LT(angle(quat(b.tip_pose.orientation), quat(c.tip_pose.orientation)), 1e-13);
  EXPECT_NEAR(b.energy, c.energy, 1e-12 * c.energy);
  EXPECT_EQ(b.residual, 0.0);
  // The same load given in `sensor` (rod_base turned +90 deg about z): only rotated.
  const Quat qs(Eigen::AngleAxisd(0.5 * M_PI, Vec3::UnitZ()));
  SolveRod rot;
  rot.request.mode = SolveRod::Request::CLAMPED_WRENCH;
  rot.request.wrench = wrenchMsg(qs.conjugate() * kF, qs.conjugate() * kM, "sensor");
  rot.request.wrench.header.stamp = ros::Time(0);
  ASSERT_TRUE(call(client_, rot));
  ASSERT_TRUE(rot.response.success) << rot.response.message;
  EXPECT_LT((vec(rot.response.configuration.tip_pose.position) - vec(c.tip_pose.position)).norm() / L, 1e-12);
}

// CLAMPED_POSE: the answer lands on the requested pose, and so does the Cosserat integrator started from its base
// wrench, for it and every other equilibrium listed. BASE_WRENCH with BOTH_CLAMPED says which problem it is.
// At exactly L: the straight twisted rod with zero force, saying the axial force is indeterminate.
TEST_F(ClampedTest, ServiceClampedPose) {
  const Vec3 target_p = Vec3(0.6, 0.3, 0.3) * L;
  const Quat target_q(Eigen::AngleAxisd(Vec3(0.5, 0.3, -0.4).norm(), Vec3(0.5, 0.3, -0.4).normalized()));
  SolveRod srv;
  srv.request.mode = SolveRod::Request::CLAMPED_POSE;
  srv.request.tip_pose = poseMsg(target_p, target_q);
  ASSERT_TRUE(call(client_, srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  const RodConfiguration& c = srv.response.configuration;
  EXPECT_EQ(c.boundary, RodConfiguration::BOUNDARY_BOTH_CLAMPED);
  EXPECT_EQ(c.status, RodConfiguration::GENERAL);
  EXPECT_LT(c.residual, 1e-12);
  EXPECT_LT((vec(c.tip_pose.position) - target_p).norm() / L, 1e-12);
  EXPECT_LT(angle(quat(c.tip_pose.orientation), target_q), 1e-12);
  EXPECT_EQ(c.base_pose.orientation.w, 1.0);
  ASSERT_GE(srv.response.centerline.poses.size(), 2u);
  EXPECT_LT((vec(srv.response.centerline.poses.back().pose.position) - target_p).norm() / L, 1e-12);
  EXPECT_EQ(vec(srv.response.centerline.poses.front().pose.position).norm(), 0.0);
  for (const auto& b : srv.response.branches) {
    EXPECT_EQ(b.boundary, RodConfiguration::BOUNDARY_BOTH_CLAMPED);
    const auto res = integrateFromBase(b);
    ASSERT_TRUE(res.ok);
    EXPECT_LT((res.states.back().r - target_p).norm() / L, 1e-9);
    EXPECT_LT(angle(materialFrame(res.states.back()), target_q), 1e-9);
  }
  expectDistinct(srv.response.branches);
  SolveRod chart;
  chart.request.mode = SolveRod::Request::BASE_WRENCH;
  chart.request.base_wrench = c.base_wrench;
  chart.request.boundary = SolveRod::Request::BOUNDARY_BOTH_CLAMPED;
  ASSERT_TRUE(call(client_, chart));
  ASSERT_TRUE(chart.response.success) << chart.response.message;
  EXPECT_EQ(chart.response.configuration.boundary, RodConfiguration::BOUNDARY_BOTH_CLAMPED);
  EXPECT_LT((vec(chart.response.configuration.tip_pose.position) - target_p).norm() / L, 1e-12);
  // Exactly at L, twisted by 0.5 rad about x: n = 0, m(0) = C phi / L along x.
  SolveRod full;
  full.request.mode = SolveRod::Request::CLAMPED_POSE;
  full.request.tip_pose = poseMsg(Vec3(L, 0, 0), Quat(Eigen::AngleAxisd(0.5, Vec3::UnitX())));
  ASSERT_TRUE(call(client_, full));
  ASSERT_TRUE(full.response.success) << full.response.message;
  const RodConfiguration& f = full.response.configuration;
  EXPECT_EQ(f.status, RodConfiguration::STRAIGHT);
  EXPECT_NE(f.message.find("indeterminate"), std::string::npos) << f.message;
  EXPECT_NE(full.response.message.find("indeterminate"), std::string::npos) << full.response.message;
  EXPECT_EQ(baseForce(f).norm(), 0.0);
  EXPECT_NEAR(f.base_wrench.torque.x, kStiff.C * 0.5 / L, 1e-12 * kStiff.C / L);
  EXPECT_NEAR(f.twist_rate, 0.5 / L, 1e-12 / L);
  EXPECT_EQ(f.curvature, 0.0);
}

// The tie to the old world: each helix of a free rod under a wrench (WRENCH), clamped at its base_pose — the load
// rotated into that frame — is in the CLAMPED_WRENCH answer set with the same shape, reported as the helix it is.
TEST_F(ClampedTest, TheHelicesOfAFreeRodAreClampedEquilibria) {
  // The paper's Fig. 4 start (README): F = 47.5 N, tip torque (0.2375, 0, 23.435) N m, R = 5 mm.
  const Vec3 F(0, 0, 47.5), M(0.2375, 0, 23.434974);
  SolveRod w;
  w.request.mode = SolveRod::Request::WRENCH;
  w.request.wrench = wrenchMsg(F, M);
  ASSERT_TRUE(call(client_, w));
  ASSERT_TRUE(w.response.success) << w.response.message;
  ASSERT_GE(w.response.branches.size(), 2u);
  int matched = 0;
  for (const auto& h : w.response.branches) {
    if (h.status != RodConfiguration::OK) continue;
    const Quat Rb = quat(h.base_pose.orientation);  // the Frenet frame at the base: x = tangent
    SolveRod c;
    c.request.mode = SolveRod::Request::CLAMPED_WRENCH;
    c.request.wrench = wrenchMsg(Rb.conjugate() * F, Rb.conjugate() * M);
    ASSERT_TRUE(call(client_, c));
    ASSERT_TRUE(c.response.success) << c.response.message;
    const Vec3 tip = Rb.conjugate() * (vec(h.tip_pose.position) - vec(h.base_pose.position));
    const RodConfiguration* best = nullptr;
    for (const auto& b : c.response.branches)
      if (!best || (vec(b.tip_pose.position) - tip).norm() < (vec(best->tip_pose.position) - tip).norm()) best = &b;
    ASSERT_NE(best, nullptr);
    EXPECT_LT((vec(best->tip_pose.position) - tip).norm(), 1e-10 * L) << "helix beta = " << h.beta;
    // The same shape, and reported as the helix: status OK and the helix fields of the free rod's branch.
    EXPECT_EQ(best->status, RodConfiguration::OK) << best->message;
    EXPECT_NEAR(best->radius, h.radius, 1e-9 * h.radius);
    EXPECT_NEAR(best->theta, h.theta, 1e-9);
    EXPECT_NEAR(best->helix_angle, h.helix_angle, 1e-9);
    EXPECT_NEAR(best->turns, h.turns, 1e-9 * std::fabs(h.turns));
    EXPECT_NEAR(best->pitch, h.pitch, 1e-9 * std::fabs(h.pitch) + 1e-12);
    EXPECT_NEAR(best->curvature, h.curvature, 1e-9 * h.curvature);
    EXPECT_NEAR(best->torsion, h.torsion, 1e-9 * std::fabs(h.curvature));
    EXPECT_EQ(best->chi, h.chi);
    EXPECT_EQ(best->handedness, h.handedness);
    EXPECT_EQ(best->tension, h.tension);
    EXPECT_NEAR(best->axial_force, h.axial_force, 1e-12 * F.norm());
    EXPECT_NEAR(best->twist_moment, h.twist_moment, 1e-9 * M.norm());
    EXPECT_NEAR(best->energy, h.energy, 1e-9 * h.energy);
    // The tangent at the tip; the helix's own tip tangent turned into the clamp's frame.
    const Vec3 t = quat(best->tip_pose.orientation) * Vec3::UnitX();
    EXPECT_LT((t - Rb.conjugate() * (quat(h.tip_pose.orientation) * Vec3::UnitX())).norm(), 1e-10);
    ++matched;
  }
  EXPECT_GE(matched, 2);
}

TEST_F(ClampedTest, ServiceRejectsBadClampedRequests) {
  auto rejected = [&](SolveRod& srv, const std::string& word) {
    ASSERT_TRUE(call(client_, srv));
    EXPECT_FALSE(srv.response.success);
    EXPECT_EQ(srv.response.configuration.status, RodConfiguration::INVALID_INPUT) << srv.response.message;
    EXPECT_NE(srv.response.message.find(word), std::string::npos) << srv.response.message;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SolveRod s;
  s.request.mode = SolveRod::Request::CLAMPED_WRENCH;
  s.request.wrench = wrenchMsg(Vec3(nan, 0, 1), Vec3::Zero());
  rejected(s, "NaN");
  s.request.wrench = wrenchMsg(kF, kM, "no_such_frame");
  rejected(s, "no_such_frame");
  s.request.wrench = wrenchMsg(kF, kM);
  s.request.method = "steepest_descent";
  rejected(s, "does not apply");
  SolveRod p;
  p.request.mode = SolveRod::Request::CLAMPED_POSE;
  p.request.tip_pose = poseMsg(Vec3(nan, 0, 0), Quat::Identity());
  rejected(p, "NaN");
  p.request.tip_pose = poseMsg(Vec3(0.5 * L, 0, 0), Quat::Identity());
  p.request.tip_pose.orientation.x = nan;
  rejected(p, "NaN");
  p.request.tip_pose.orientation = geometry_msgs::Quaternion();  // all zero: not a rotation
  rejected(p, "unit quaternion");
  p.request.tip_pose.orientation.w = 1.1;
  rejected(p, "unit quaternion");
  p.request.tip_pose = poseMsg(Vec3(0.9, 0.5, 0.0) * L, Quat::Identity());
  rejected(p, "farther");
  SolveRod b;
  b.request.mode = SolveRod::Request::BASE_WRENCH;
  b.request.base_wrench = wrenchMsg(kF, kM).wrench;
  for (uint8_t bad : {0, 3, 255}) {
    b.request.boundary = bad;
    rejected(b, "boundary");
  }
  b.request.boundary = SolveRod::Request::BOUNDARY_CLAMPED;
  b.request.base_wrench.torque.y = nan;
  rejected(b, "NaN");
  p.request.tip_pose = poseMsg(Vec3(0.5 * L, 0.2 * L, 0), Quat::Identity());
  for (double bad : {0.1, 17.0, -1.0, nan}) {
    p.request.search_budget = bad;
    rejected(p, "search_budget");
  }
}

// SolveRod's search_budget reaches the search: a steel rod (the rod fields of the request) held at a pose whose
// stable equilibrium (margin 5e-4) lies beyond 640 Newton runs (docs/clamped.md §7, test_core's
// TheBudgetReachesStableEquilibriaBeyondFewerStarts) lists it with search_budget 4 (1280 runs).
TEST_F(ClampedTest, ServiceSearchBudgetReachesTheSearch) {
  helix_rod::core::RodParameters steel;
  steel.youngs_modulus = 200e9;
  steel.poisson_ratio = 0.3;
  steel.diameter = 2e-3;
  steel.length = 0.5;
  const double A = helix_rod::core::stiffness(steel).A, Ls = steel.length;
  Eigen::Matrix<double, 6, 1> x;  // the equilibrium's scaled base wrench (n L^2/A, m(0) L/A)
  x << -25.212506730769913, 19.761901126232729, -13.158090827262754, 1.0177304112022929, -0.10270304603575031,
      8.5521545714195248;
  SolveRod srv;
  srv.request.mode = SolveRod::Request::CLAMPED_POSE;
  srv.request.rod.youngs_modulus = steel.youngs_modulus;
  srv.request.rod.poisson_ratio = steel.poisson_ratio;
  srv.request.rod.diameter = steel.diameter;
  srv.request.rod.length = steel.length;
  srv.request.tip_pose = poseMsg(Vec3(0.24366146846052095, 0.041656759346579475, -0.0028312508993549867),
                                 Quat(-0.59964285328270184, 0.78691221136369804, 0.03337369360087758,
                                      -0.14171738315785254).normalized());
  srv.request.search_budget = 4.0;
  ASSERT_TRUE(call(client_, srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  bool listed = false;
  for (const RodConfiguration& b : srv.response.branches) {
    Eigen::Matrix<double, 6, 1> y;
    y << baseForce(b) * (Ls * Ls / A), baseMoment(b) * (Ls / A);
    if ((y - x).norm() > 1e-6 * (1.0 + x.norm())) continue;
    listed = true;
    EXPECT_EQ(b.stability, RodConfiguration::STABLE) << b.message;
    EXPECT_GT(b.stability_margin, 0.0);
  }
  EXPECT_TRUE(listed) << srv.response.branches.size() << " branches: " << srv.response.message;
}

// ~wrench with ~boundary clamped: a short ramp along the load ray lambda (F, M). Each answer is the clamped rod
// that holds its load (m(L) = M), the shapes move continuously, and the last one is the service's cold answer to
// the same load (the quasi-static loading along that ray); configuration, Path and tube are latched; tf carries the
// tip's material frame and the axis frame on the wrench's central axis.
TEST_F(ClampedTest, NodeFollowsAClampedWrenchRamp) {
  const int steps = 8;
  std::vector<RodConfiguration> got;
  for (int i = 1; i <= steps; ++i) {
    const double lambda = static_cast<double>(i) / steps;
    const geometry_msgs::WrenchStamped w = wrenchMsg(lambda * kF, lambda * kM);
    wrench_pub_.publish(w);
    RodConfiguration c;
    ASSERT_TRUE(answer(w.header.stamp, &c)) << "no answer to step " << i;
    EXPECT_EQ(c.boundary, RodConfiguration::BOUNDARY_CLAMPED);
    EXPECT_NE(c.message.find("continued"), std::string::npos) << c.message;
    EXPECT_LT((tipMoment(c) - lambda * kM).norm(), 1e-10 * lambda * (kM.norm() + kF.norm() * L)) << "step " << i;
    if (!got.empty()) {
      EXPECT_LT((vec(c.tip_pose.position) - vec(got.back().tip_pose.position)).norm(), 0.2 * L) << "step " << i;
    }
    got.push_back(c);
  }
  SolveRod srv;
  srv.request.mode = SolveRod::Request::CLAMPED_WRENCH;
  srv.request.wrench = wrenchMsg(kF, kM);
  ASSERT_TRUE(call(client_, srv));
  ASSERT_TRUE(srv.response.success);
  const RodConfiguration& last = got.back();
  EXPECT_LT((vec(last.tip_pose.position) - vec(srv.response.configuration.tip_pose.position)).norm() / L, 1e-10);
  expectIntegratedTip(last, 1e-9, "the ramp's last equilibrium");
  // The display draws the last load within 1/display_rate; then a late subscriber gets the last configuration,
  // the Path and the tube of it (latched).
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(5.0);
  while (ros::WallTime::now() < end) {
    {
      std::lock_guard<std::mutex> l(inbox.mu);
      if (inbox.path.header.stamp == last.header.stamp && !inbox.marker.markers.empty() &&
          inbox.marker.markers.back().header.stamp == last.header.stamp)
        break;
    }
    ros::WallDuration(0.005).sleep();
  }
  const auto cfg =
      ros::topic::waitForMessage<RodConfiguration>("/helix_rod/configuration", nh_, ros::Duration(10.0));
  ASSERT_TRUE(cfg != nullptr);
  EXPECT_EQ(cfg->header.stamp, last.header.stamp);
  const auto path = ros::topic::waitForMessage<nav_msgs::Path>("/helix_rod/centerline", nh_, ros::Duration(10.0));
  ASSERT_TRUE(path != nullptr);
  EXPECT_EQ(path->header.stamp, last.header.stamp);
  ASSERT_GE(path->poses.size(), 8u);
  EXPECT_EQ(vec(path->poses.front().pose.position).norm(), 0.0);
  EXPECT_LT(angle(quat(path->poses.front().pose.orientation), Quat::Identity()), 1e-15);
  EXPECT_LT((vec(path->poses.back().pose.position) - vec(last.tip_pose.position)).norm(), 1e-15);
  const auto markers =
      ros::topic::waitForMessage<visualization_msgs::MarkerArray>("/helix_rod/markers", nh_, ros::Duration(10.0));
  ASSERT_TRUE(markers != nullptr);
  const visualization_msgs::Marker* tube = nullptr;
  for (const auto& m : markers->markers)
    if (m.ns == "tube" && m.action == visualization_msgs::Marker::ADD) tube = &m;
  ASSERT_NE(tube, nullptr);
  EXPECT_EQ(tube->type, visualization_msgs::Marker::TRIANGLE_LIST);
  EXPECT_EQ(tube->header.stamp, last.header.stamp);
  // Every vertex of the tube's sides is one radius from the centerline (its chords, 0.01 d tolerance).
  const std::size_t body = (path->poses.size() - 1) * 16u * 6u;
  ASSERT_GE(tube->points.size(), body);
  double worst = 0.0;
  for (std::size_t i = 0; i < body; i += 5) {
    const Vec3 p = vec(tube->points[i]);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j + 1 < path->poses.size(); ++j) {
      const Vec3 a = vec(path->poses[j].pose.position), b = vec(path->poses[j + 1].pose.position);
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (p - (a + t * (b - a))).norm());
    }
    worst = std::max(worst, std::fabs(best - 0.5 * kRod.diameter));
  }
  EXPECT_LT(worst, 0.02 * kRod.diameter);
  // tf: the tip frame is the material frame at the tip; the axis frame on the central axis, z along it.
  tf2_ros::Buffer buf;
  tf2_ros::TransformListener lis(buf);
  std::string err;
  ASSERT_TRUE(buf.canTransform("rod_base", "rod_tip", ros::Time(0), ros::Duration(5.0), &err)) << err;
  ASSERT_TRUE(buf.canTransform("rod_base", "rod_axis", ros::Time(0), ros::Duration(5.0), &err)) << err;
  const auto tip = buf.lookupTransform("rod_base", "rod_tip", ros::Time(0));
  EXPECT_LT((vec(tip.transform.translation) - vec(last.tip_pose.position)).norm(), 1e-15);
  EXPECT_LT(angle(quat(tip.transform.rotation), quat(last.tip_pose.orientation)), 1e-12);
  const auto ax = buf.lookupTransform("rod_base", "rod_axis", ros::Time(0));
  const Vec3 k = vec(last.axis_direction);
  EXPECT_LT((vec(ax.transform.translation) - vec(last.axis_point)).norm(), 1e-15);
  EXPECT_LT((quat(ax.transform.rotation) * Vec3::UnitZ() - k).norm(), 1e-12);
  // The axis point is on the central axis: there the moment is along k (Poinsot).
  const Vec3 m_axis = baseMoment(last) - vec(last.axis_point).cross(baseForce(last));
  EXPECT_LT(m_axis.cross(k).norm(), 1e-12 * baseMoment(last).norm());
}

// ~tip_pose in another tf frame: the whole pose (translation and rotation) is carried into the base frame; the
// answer holds that pose; the node continues from it (a second, nearby pose). Then bad input keeps that state.
TEST_F(ClampedTest, NodeHoldsATipPoseGivenInAnotherFrame) {
  const Vec3 pb = Vec3(0.7, 0.2, -0.15) * L;
  const Quat qb(Eigen::AngleAxisd(0.6, Vec3(0.2, 1.0, 0.5).normalized()));
  // The same pose in the gripper frame: T^-1 (pb, qb).
  const Vec3 pg = kGripperQ.conjugate() * (pb - kGripperT);
  const Quat qg = kGripperQ.conjugate() * qb;
  const ros::Time st = publishPose(poseMsg(pg, qg), "gripper");
  RodConfiguration c;
  ASSERT_TRUE(answer(st, &c));
  EXPECT_EQ(c.boundary, RodConfiguration::BOUNDARY_BOTH_CLAMPED);
  EXPECT_EQ(c.header.frame_id, "rod_base");
  EXPECT_LT((vec(c.tip_pose.position) - pb).norm() / L, 1e-12);
  EXPECT_LT(angle(quat(c.tip_pose.orientation), qb), 1e-12);
  expectIntegratedTip(c, 1e-9, "held tip pose");
  // A nearby pose: continued (the same branch moves a little).
  const Vec3 pb2 = pb + Vec3(-0.02, 0.01, 0.02) * L;
  const ros::Time st2 = publishPose(poseMsg(pb2, qb));
  RodConfiguration c2;
  ASSERT_TRUE(answer(st2, &c2));
  EXPECT_NE(c2.message.find("continued from the previous equilibrium"), std::string::npos) << c2.message;
  EXPECT_LT((vec(c2.tip_pose.position) - pb2).norm() / L, 1e-12);
  EXPECT_LT((baseMoment(c2) - baseMoment(c)).norm() * L / kStiff.A, 0.5);
  // Bad input: each is refused with its reason on /diagnostics; nothing is published, the latched state stays.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  geometry_msgs::Pose bad = poseMsg(pb, qb);
  bad.position.y = nan;
  expectRejected([&] { publishPose(bad); }, "NaN");
  bad = poseMsg(pb, qb);
  bad.orientation.z = nan;
  expectRejected([&] { publishPose(bad); }, "NaN");
  bad.orientation = geometry_msgs::Quaternion();
  expectRejected([&] { publishPose(bad); }, "unit quaternion");
  expectRejected([&] { publishPose(poseMsg(Vec3(0.9, 0.5, 0.0) * L, Quat::Identity())); }, "farther");
  expectRejected([&] { publishPose(poseMsg(pb, qb), "no_such_frame"); }, "no_such_frame");
  expectRejected([&] { wrench_pub_.publish(wrenchMsg(Vec3(nan, 0, 1), kM)); }, "NaN");
  const auto latched =
      ros::topic::waitForMessage<RodConfiguration>("/helix_rod/configuration", nh_, ros::Duration(10.0));
  ASSERT_TRUE(latched != nullptr);
  EXPECT_EQ(latched->header.stamp, st2);
  // And the state it continues from is still the last good one.
  const Vec3 pb3 = pb2 + Vec3(0.01, 0.0, -0.01) * L;
  const ros::Time st3 = publishPose(poseMsg(pb3, qb));
  RodConfiguration c3;
  ASSERT_TRUE(answer(st3, &c3));
  EXPECT_LT((vec(c3.tip_pose.position) - pb3).norm() / L, 1e-12);
  EXPECT_LT((baseMoment(c3) - baseMoment(c2)).norm() * L / kStiff.A, 0.5);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_clamped");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  tf2_ros::StaticTransformBroadcaster stb;
  std::vector<geometry_msgs::TransformStamped> ts(2);
  for (auto& t : ts) {
    t.header.stamp = ros::Time::now();
    t.header.frame_id = "rod_base";
  }
  ts[0].child_frame_id = "sensor";  // rotated +90 deg about z
  ts[0].transform.rotation.z = std::sqrt(0.5);
  ts[0].transform.rotation.w = std::sqrt(0.5);
  ts[1].child_frame_id = "gripper";
  ts[1].transform.translation.x = kGripperT.x();
  ts[1].transform.translation.y = kGripperT.y();
  ts[1].transform.translation.z = kGripperT.z();
  ts[1].transform.rotation.x = kGripperQ.x();
  ts[1].transform.rotation.y = kGripperQ.y();
  ts[1].transform.rotation.z = kGripperQ.z();
  ts[1].transform.rotation.w = kGripperQ.w();
  stb.sendTransform(ts);
  const int rc = RUN_ALL_TESTS();
  ros::shutdown();
  return rc;
}
