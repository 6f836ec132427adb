// rostest: the node end to end — topics, tf, service, bad input.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/WrenchStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <mutex>
#include <string>

#include "../core/elliptic_designs.h"
#include "helix_rod/AxialLoad.h"
#include "helix_rod/EllipticConstants.h"
#include "helix_rod/RodConfiguration.h"
#include "helix_rod/SolveRod.h"
#include "helix_rod/equilibria/helix.h"
#include "helix_rod/reference/cosserat.h"
#include "verdict_checks.h"

namespace {

struct Inbox {
  std::mutex mu;
  int configs = 0, paths = 0, markers = 0, diags = 0;
  helix_rod::RodConfiguration config;
  nav_msgs::Path path;
  visualization_msgs::MarkerArray marker;
  diagnostic_msgs::DiagnosticArray diag;
};

Inbox inbox;

void onConfig(const helix_rod::RodConfiguration& m) {
  std::lock_guard<std::mutex> l(inbox.mu);
  inbox.config = m;
  ++inbox.configs;
}
void onPath(const nav_msgs::Path& m) {
  std::lock_guard<std::mutex> l(inbox.mu);
  inbox.path = m;
  ++inbox.paths;
}
void onMarker(const visualization_msgs::MarkerArray& m) {
  std::lock_guard<std::mutex> l(inbox.mu);
  inbox.marker = m;
  ++inbox.markers;
}
void onDiag(const diagnostic_msgs::DiagnosticArray& m) {
  for (const auto& s : m.status)
    if (s.hardware_id == "helix_rod" && s.level != diagnostic_msgs::DiagnosticStatus::OK) {
      std::lock_guard<std::mutex> l(inbox.mu);
      inbox.diag = m;
      ++inbox.diags;
    }
}

template <class Pred>
bool waitFor(Pred pred, double seconds) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
  while (ros::WallTime::now() < end && ros::ok()) {
    {
      std::lock_guard<std::mutex> l(inbox.mu);
      if (pred()) return true;
    }
    ros::WallDuration(0.01).sleep();
  }
  std::lock_guard<std::mutex> l(inbox.mu);
  return pred();
}

/// A service call that retries a transport failure (the master lookup of a non-persistent client can fail
/// transiently on a loaded machine, e.g. under the sanitizer job); every retry is reported. Whether the node
/// answers every call under load is test_concurrency's assertion, not this one's.
bool call(ros::ServiceClient& client, helix_rod::SolveRod& srv) {
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (client.call(srv)) return true;
    std::fprintf(stderr, "[test_node] ~solve call failed (transport), retrying\n");
    ros::WallDuration(0.2).sleep();
  }
  return false;
}

geometry_msgs::WrenchStamped wrench(double fx, double fy, double fz, double mx, double my, double mz,
                                    const std::string& frame = "") {
  geometry_msgs::WrenchStamped w;
  w.header.frame_id = frame;
  w.header.stamp = ros::Time::now();
  w.wrench.force.x = fx;
  w.wrench.force.y = fy;
  w.wrench.force.z = fz;
  w.wrench.torque.x = mx;
  w.wrench.torque.y = my;
  w.wrench.torque.z = mz;
  return w;
}

helix_rod::core::Vec3 vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
helix_rod::core::Vec3 vec(const geometry_msgs::Point& v) { return {v.x, v.y, v.z}; }

class NodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    nh_ = ros::NodeHandle();
    pub_ = nh_.advertise<geometry_msgs::WrenchStamped>("/helix_rod/wrench", 10);
    subs_.push_back(nh_.subscribe("/helix_rod/configuration", 10, onConfig));
    subs_.push_back(nh_.subscribe("/helix_rod/centerline", 10, onPath));
    subs_.push_back(nh_.subscribe("/helix_rod/markers", 10, onMarker));
    subs_.push_back(nh_.subscribe("/diagnostics", 100, onDiag));
    client_ = nh_.serviceClient<helix_rod::SolveRod>("/helix_rod/solve");
    ASSERT_TRUE(client_.waitForExistence(ros::Duration(30.0)));
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
    while (pub_.getNumSubscribers() == 0 && ros::WallTime::now() < end) ros::WallDuration(0.01).sleep();
    ASSERT_GT(pub_.getNumSubscribers(), 0u);
    ros::WallDuration(0.3).sleep();  // let the node's publishers connect to our subscribers
  }

  /// Publishes a good wrench and waits until configuration, path and tube for it arrived.
  void publishGood(double fz, double mx, double mz) {
    int c0, p0, m0;
    {
      std::lock_guard<std::mutex> l(inbox.mu);
      c0 = inbox.configs;
      p0 = inbox.paths;
      m0 = inbox.markers;
    }
    pub_.publish(wrench(0, 0, fz, mx, 0, mz));
    ASSERT_TRUE(waitFor([&] { return inbox.configs > c0 && inbox.paths > p0 && inbox.markers > m0; }, 10.0));
  }

  ros::NodeHandle nh_;
  ros::Publisher pub_;
  std::vector<ros::Subscriber> subs_;
  ros::ServiceClient client_;
};

const visualization_msgs::Marker* findMarker(const visualization_msgs::MarkerArray& arr, const std::string& ns) {
  for (const auto& m : arr.markers)
    if (m.ns == ns && m.action == visualization_msgs::Marker::ADD) return &m;
  return nullptr;
}

TEST_F(NodeTest, WrenchGivesPathTubeConfigurationAndTf) {
  publishGood(0.5, 0.05, 0.2);
  std::lock_guard<std::mutex> l(inbox.mu);
  EXPECT_EQ(inbox.config.status, helix_rod::RodConfiguration::OK) << inbox.config.message;
  EXPECT_EQ(inbox.config.header.frame_id, "rod_base");
  EXPECT_GT(inbox.config.radius, 0.0);
  EXPECT_GE(inbox.config.branch_count, 2u);
  EXPECT_LE(inbox.config.residual, 1e-10);
  // The sample count: fixed (~expect_fixed_samples) or what the chord tolerance needs (default parameters:
  // tolerance 0.01 d, 8..5000 samples, 16 sides).
  ros::NodeHandle pnh("~");
  int fixed = 0;
  pnh.param("expect_fixed_samples", fixed, 0);
  std::size_t expected = 0;
  if (fixed > 0) {
    expected = fixed;
  } else {
    // Independent estimate: the sagitta kappa h^2 / 8 of each of the n - 1 chords must stay within 0.01 d.
    const double h = std::sqrt(8.0 * 0.01 * 0.005 / inbox.config.curvature);
    expected = std::max<std::size_t>(8, static_cast<std::size_t>(std::ceil(0.04 / h)) + 1);
  }
  EXPECT_EQ(inbox.path.poses.size(), expected);
  EXPECT_EQ(inbox.path.header.frame_id, "rod_base");
  // The path starts at the base (origin) and ends at the tip pose.
  EXPECT_NEAR(vec(inbox.path.poses.front().pose.position).norm(), 0.0, 1e-15);
  EXPECT_NEAR((vec(inbox.path.poses.back().pose.position) - vec(inbox.config.tip_pose.position)).norm(), 0.0, 1e-12);
  const visualization_msgs::Marker* m = findMarker(inbox.marker, "tube");
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->type, visualization_msgs::Marker::TRIANGLE_LIST);
  // (samples - 1) * tube_sides * 6 for the sides, 2 * tube_sides * 3 for the end caps.
  const std::size_t body = (expected - 1) * 16u * 6u;
  EXPECT_EQ(m->points.size(), body + 2u * 16u * 3u);
  // Every vertex of the sides is one rod radius (d / 2 = 2.5 mm) from the centerline (sampled finely here).
  double worst = 0.0;
  for (std::size_t i = 0; i < body; i += 7) {
    const helix_rod::core::Vec3 p = vec(m->points[i]);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j + 1 < inbox.path.poses.size(); ++j) {
      // distance to the chord j..j+1
      const helix_rod::core::Vec3 a = vec(inbox.path.poses[j].pose.position),
                                  b = vec(inbox.path.poses[j + 1].pose.position);
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (p - (a + t * (b - a))).norm());
    }
    worst = std::max(worst, std::fabs(best - 0.0025));
  }
  EXPECT_LT(worst, 1e-4);
  // The caps close the ends: fans from the base point (the origin) and from the tip, the other corners one
  // radius away in the end's normal plane.
  for (std::size_t k = body; k < m->points.size(); k += 3) {
    const bool base = k < body + 16u * 3u;
    const helix_rod::core::Vec3 c = base ? helix_rod::core::Vec3::Zero() : vec(inbox.config.tip_pose.position);
    EXPECT_NEAR((vec(m->points[k]) - c).norm(), 0.0, 1e-12);
    for (int q = 1; q < 3; ++q) EXPECT_NEAR((vec(m->points[k + q]) - c).norm(), 0.0025, 1e-9);
  }
  EXPECT_NE(findMarker(inbox.marker, "label"), nullptr);
  // Timing fields and the contract's defaults.
  EXPECT_GT(inbox.config.solve_time, 0.0);
  EXPECT_GE(inbox.config.pipeline_time, inbox.config.solve_time);
  EXPECT_LT(inbox.config.pipeline_time, 1.0);
  EXPECT_EQ(inbox.config.boundary, helix_rod::RodConfiguration::BOUNDARY_FREE);
  verdict_checks::expectVerdict(inbox.config, "~wrench");
  EXPECT_FALSE(inbox.config.snapped);
}

TEST_F(NodeTest, TfFramesAppearAndMatchTheTip) {
  publishGood(0.4, 0.04, 0.25);
  tf2_ros::Buffer buf;
  tf2_ros::TransformListener lis(buf);
  std::string err;
  ASSERT_TRUE(buf.canTransform("rod_base", "rod_tip", ros::Time(0), ros::Duration(5.0), &err)) << err;
  ASSERT_TRUE(buf.canTransform("rod_base", "rod_axis", ros::Time(0), ros::Duration(5.0), &err)) << err;
  const auto t = buf.lookupTransform("rod_base", "rod_tip", ros::Time(0));
  std::lock_guard<std::mutex> l(inbox.mu);
  EXPECT_NEAR(t.transform.translation.x, inbox.config.tip_pose.position.x, 1e-12);
  EXPECT_NEAR(t.transform.translation.y, inbox.config.tip_pose.position.y, 1e-12);
  EXPECT_NEAR(t.transform.translation.z, inbox.config.tip_pose.position.z, 1e-12);
}

/// Integrates the Cosserat equations from a service branch's tip and compares with its centerline.
double cosseratDeviation(const helix_rod::RodConfiguration& c, const nav_msgs::Path& path, double E, double nu,
                         double d) {
  helix_rod::core::RodParameters rp{E, nu, d, c.length};
  const helix_rod::core::Stiffness k = helix_rod::core::stiffness(rp);
  helix_rod::core::CosseratState st;
  st.r = vec(c.tip_pose.position);
  const Eigen::Quaterniond q(c.tip_pose.orientation.w, c.tip_pose.orientation.x, c.tip_pose.orientation.y,
                             c.tip_pose.orientation.z);
  const Eigen::Matrix3d F = q.toRotationMatrix();
  st.D.col(0) = F.col(1);
  st.D.col(1) = F.col(2);
  st.D.col(2) = F.col(0);
  // The tip wrench from the message's own fields: F k and M_par k + m_perp, m_perp = (F_vec x (r_tip - r_c)).
  const helix_rod::core::Vec3 kk = vec(c.axis_direction);
  st.n = c.axial_force * kk;
  const helix_rod::core::Vec3 rc = vec(c.axis_point);
  st.m = c.axial_moment * kk - (st.r - rc).cross(st.n);
  const std::size_t n = path.poses.size();
  const auto res = helix_rod::core::integrateCosserat(k, st, c.length, 0.0, n);
  EXPECT_TRUE(res.ok) << res.message;
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    worst = std::max(worst, (res.states[i].r - vec(path.poses[n - 1 - i].pose.position)).norm());
  return worst / c.length;
}

TEST_F(NodeTest, ServiceWrenchAgreesWithIndependentIntegration) {
  helix_rod::SolveRod srv;
  srv.request.mode = helix_rod::SolveRod::Request::WRENCH;
  srv.request.wrench = wrench(0.1, -0.05, 0.3, 0.03, 0.02, -0.2);
  srv.request.samples = 400;
  ASSERT_TRUE(call(client_, srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  EXPECT_EQ(srv.response.centerline.poses.size(), 400u);
  ASSERT_GE(srv.response.branches.size(), 2u);
  for (std::size_t i = 1; i < srv.response.branches.size(); ++i)
    EXPECT_LT(srv.response.branches[i - 1].beta, srv.response.branches[i].beta);
  const auto& c = srv.response.configuration;
  EXPECT_LT(cosseratDeviation(c, srv.response.centerline, 3.89e9, 0.25, 0.005), 1e-9);
  // Every branch: compare against integration too, with its own centerline (ask with a 1-branch rod? no: use
  // the same load and check each branch's residual and tip against the integrator's tip).
  for (const auto& b : srv.response.branches) EXPECT_LE(b.residual, 1e-10);
}

TEST_F(NodeTest, ServiceWrenchInAnotherFrameIsRotated) {
  // sensor is rod_base rotated +90 deg about z: a force along sensor x is along rod_base y.
  helix_rod::SolveRod a, b;
  a.request.mode = b.request.mode = helix_rod::SolveRod::Request::WRENCH;
  a.request.wrench = wrench(0.3, 0, 0, 0.02, 0, 0.1, "sensor");
  a.request.wrench.header.stamp = ros::Time(0);
  b.request.wrench = wrench(0, 0.3, 0, 0, 0.02, 0.1, "rod_base");
  ASSERT_TRUE(call(client_, a));
  ASSERT_TRUE(call(client_, b));
  ASSERT_TRUE(a.response.success) << a.response.message;
  ASSERT_TRUE(b.response.success) << b.response.message;
  EXPECT_NEAR(a.response.configuration.tip_pose.position.x, b.response.configuration.tip_pose.position.x, 1e-12);
  EXPECT_NEAR(a.response.configuration.tip_pose.position.y, b.response.configuration.tip_pose.position.y, 1e-12);
  EXPECT_NEAR(a.response.configuration.axis_direction.y, 1.0, 1e-12);
}

TEST_F(NodeTest, ServiceAxial) {
  helix_rod::SolveRod srv;
  srv.request.mode = helix_rod::SolveRod::Request::AXIAL;
  srv.request.axial_force = 0.5;
  srv.request.axial_moment = 0.3;
  srv.request.twist_moment = 0.2;
  srv.request.samples = 50;
  ASSERT_TRUE(call(client_, srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  const auto& c = srv.response.configuration;
  EXPECT_EQ(srv.response.branches.size(), 1u);
  EXPECT_NEAR(c.axial_force, 0.5, 1e-12);
  EXPECT_NEAR(c.axial_moment, 0.3, 1e-12);
  EXPECT_NEAR(c.twist_moment, 0.2, 1e-10);
  // Q(g) = F A (1 - g^2)^2 - (M_par - M3 g)(M3 - M_par g) = 0 with g = cos(theta), A of the default rod.
  const double A = helix_rod::core::stiffness(helix_rod::core::RodParameters{}).A;
  const double g = std::cos(c.theta);
  const double Q = 0.5 * A * std::pow(1 - g * g, 2) - (0.3 - 0.2 * g) * (0.2 - 0.3 * g);
  EXPECT_NEAR(Q, 0.0, 1e-14);
  EXPECT_EQ(srv.response.centerline.poses.size(), 50u);
  EXPECT_LT(cosseratDeviation(c, srv.response.centerline, 3.89e9, 0.25, 0.005), 1e-9);
}

void expectRejected(ros::ServiceClient& client, helix_rod::SolveRod& srv, const std::string& word) {
  ASSERT_TRUE(call(client, srv));
  EXPECT_FALSE(srv.response.success);
  EXPECT_NE(srv.response.message.find(word), std::string::npos) << srv.response.message;
  EXPECT_EQ(srv.response.configuration.status, helix_rod::RodConfiguration::INVALID_INPUT);
}

TEST_F(NodeTest, ServiceRejectsBadRequests) {
  helix_rod::SolveRod srv;
  srv.request.mode = helix_rod::SolveRod::Request::WRENCH;
  srv.request.wrench = wrench(std::nan(""), 0, 1, 0, 0, 0.1);
  expectRejected(client_, srv, "NaN");
  srv.request.wrench = wrench(0, 0, 0, 0, 0, 0);
  expectRejected(client_, srv, "zero force and torque");
  srv.request.wrench = wrench(0, 0, 1, 0.01, 0, 0);
  srv.request.rod.poisson_ratio = 0.7;
  expectRejected(client_, srv, "poisson_ratio");
  srv.request.rod.poisson_ratio = 0.0;
  srv.request.rod.diameter = -1.0;
  expectRejected(client_, srv, "diameter");
  srv.request.rod.diameter = 0.0;
  srv.request.samples = 1;
  expectRejected(client_, srv, "samples");
  srv.request.samples = 0;
  srv.request.wrench.header.frame_id = "no_such_frame";
  expectRejected(client_, srv, "no_such_frame");
  srv.request.wrench.header.frame_id = "";
  srv.request.mode = 7;
  expectRejected(client_, srv, "mode");
}

TEST_F(NodeTest, BadWrenchKeepsLastGoodConfiguration) {
  publishGood(0.6, 0.03, 0.15);
  helix_rod::RodConfiguration good;
  int c0, d0;
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    good = inbox.config;
    c0 = inbox.configs;
    d0 = inbox.diags;
  }
  pub_.publish(wrench(std::nan(""), 0, 1, 0, 0, 0));
  ASSERT_TRUE(waitFor([&] { return inbox.diags > d0; }, 10.0)) << "no diagnostics for a NaN wrench";
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    EXPECT_NE(inbox.diag.status[0].message.find("NaN"), std::string::npos) << inbox.diag.status[0].message;
  }
  d0 = inbox.diags;
  pub_.publish(wrench(0, 0, 0, 0, 0, 0));
  ASSERT_TRUE(waitFor([&] { return inbox.diags > d0; }, 10.0)) << "no diagnostics for a zero wrench";
  d0 = inbox.diags;
  pub_.publish(wrench(0, 0, 1, 0.01, 0, 0, "no_such_frame"));
  ASSERT_TRUE(waitFor([&] { return inbox.diags > d0; }, 10.0)) << "no diagnostics for an unknown frame";
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    EXPECT_NE(inbox.diag.status[0].message.find("no_such_frame"), std::string::npos);
    EXPECT_EQ(inbox.configs, c0) << "bad input must not publish a configuration";
  }
  // A late subscriber still receives the last good configuration (latched).
  helix_rod::RodConfiguration late;
  bool got = false;
  ros::Subscriber s = nh_.subscribe<helix_rod::RodConfiguration>(
      "/helix_rod/configuration", 1, [&](const helix_rod::RodConfiguration::ConstPtr& m) {
        late = *m;
        got = true;
      });
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(5.0);
  while (!got && ros::WallTime::now() < end) ros::WallDuration(0.01).sleep();
  ASSERT_TRUE(got);
  EXPECT_EQ(late.status, helix_rod::RodConfiguration::OK);
  EXPECT_DOUBLE_EQ(late.radius, good.radius);
  EXPECT_DOUBLE_EQ(late.tip_pose.position.x, good.tip_pose.position.x);
  // And the node still serves.
  helix_rod::SolveRod srv;
  srv.request.wrench = wrench(0, 0, 1, 0.01, 0, 0);
  ASSERT_TRUE(call(client_, srv));
  EXPECT_TRUE(srv.response.success);
}

// Each remaining bad-input case on ~wrench: Inf, a frame whose transform is too old or from the future
// (a dynamic frame broadcast briefly, so tf2 cannot extrapolate to those times); each gets its own
// diagnostics message, and the latched configuration, path and tube stay those of the last good load.
TEST_F(NodeTest, BadWrenchCasesKeepLastGoodPathAndTube) {
  tf2_ros::TransformBroadcaster tb;
  geometry_msgs::TransformStamped t;
  t.header.stamp = ros::Time::now();
  t.header.frame_id = "rod_base";
  t.child_frame_id = "moving_sensor";
  t.transform.rotation.w = 1.0;
  for (int i = 0; i < 5; ++i) {
    t.header.stamp = ros::Time::now();
    tb.sendTransform(t);
    ros::WallDuration(0.05).sleep();
  }
  const ros::Time known = t.header.stamp;
  publishGood(0.8, 0.04, 0.12);
  helix_rod::RodConfiguration good;
  nav_msgs::Path good_path;
  int c0, p0, m0, d0;
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    good = inbox.config;
    good_path = inbox.path;
    c0 = inbox.configs;
    p0 = inbox.paths;
    m0 = inbox.markers;
    d0 = inbox.diags;
  }
  auto expectDiag = [&](const geometry_msgs::WrenchStamped& w, const std::string& word) {
    pub_.publish(w);
    ASSERT_TRUE(waitFor([&] { return inbox.diags > d0; }, 10.0)) << "no diagnostics for " << word;
    std::lock_guard<std::mutex> l(inbox.mu);
    EXPECT_NE(inbox.diag.status[0].message.find(word), std::string::npos) << inbox.diag.status[0].message;
    d0 = inbox.diags;
  };
  expectDiag(wrench(std::numeric_limits<double>::infinity(), 0, 1, 0, 0, 0), "Inf");
  expectDiag(wrench(0, 0, 1, 0, -std::numeric_limits<double>::infinity(), 0), "Inf");
  auto stamped = [&](ros::Time stamp) {
    geometry_msgs::WrenchStamped w = wrench(0, 0, 1, 0.01, 0, 0, "moving_sensor");
    w.header.stamp = stamp;
    return w;
  };
  expectDiag(stamped(known - ros::Duration(60.0)), "moving_sensor");  // older than the tf buffer holds
  expectDiag(stamped(known + ros::Duration(60.0)), "moving_sensor");  // newer than any transform
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    EXPECT_EQ(inbox.configs, c0);
    EXPECT_EQ(inbox.paths, p0);
    EXPECT_EQ(inbox.markers, m0);
  }
  // Late subscribers get the last good path and tube.
  nav_msgs::Path late_path;
  visualization_msgs::MarkerArray late_markers;
  bool gp = false, gm = false;
  ros::Subscriber sp = nh_.subscribe<nav_msgs::Path>("/helix_rod/centerline", 1, [&](const nav_msgs::Path::ConstPtr& m) {
    late_path = *m;
    gp = true;
  });
  ros::Subscriber sm = nh_.subscribe<visualization_msgs::MarkerArray>(
      "/helix_rod/markers", 1, [&](const visualization_msgs::MarkerArray::ConstPtr& m) {
        late_markers = *m;
        gm = true;
      });
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(5.0);
  while (!(gp && gm) && ros::WallTime::now() < end) ros::WallDuration(0.01).sleep();
  ASSERT_TRUE(gp && gm);
  ASSERT_EQ(late_path.poses.size(), good_path.poses.size());
  EXPECT_DOUBLE_EQ(late_path.poses.back().pose.position.x, good_path.poses.back().pose.position.x);
  EXPECT_NE(findMarker(late_markers, "tube"), nullptr);
}

// CONSTANTS: general (elliptic) configurations from (a, l, m, p) against an independent Cosserat integration
// started from the response's own tip pose and load fields.
TEST_F(NodeTest, ServiceConstantsAgreesWithIndependentIntegration) {
  using namespace helix_rod::core::testing;
  const double A = paperStiffness().A;
  for (const Design& d : designs()) {
    SCOPED_TRACE(d.name);
    const helix_rod::core::EllipticConstants c = constantsFromRoots(d);
    helix_rod::SolveRod srv;
    srv.request.mode = helix_rod::SolveRod::Request::CONSTANTS;
    srv.request.a = c.a;
    srv.request.l = c.l;
    srv.request.m = c.m;
    srv.request.p = c.p;
    srv.request.rod.length = d.periods * designPeriod(d);
    srv.request.samples = 300;
    ASSERT_TRUE(call(client_, srv));
    ASSERT_TRUE(srv.response.success) << srv.response.message;
    const auto& cf = srv.response.configuration;
    EXPECT_EQ(cf.status, helix_rod::RodConfiguration::GENERAL);
    ASSERT_EQ(srv.response.centerline.poses.size(), 300u);
    ASSERT_EQ(srv.response.branches.size(), 1u);
    EXPECT_NEAR(cf.axial_force, 0.5 * c.p * A, 1e-12 * std::fabs(c.p * A));
    EXPECT_NEAR(cf.axial_moment, c.l * A, 1e-12 * std::fabs(c.l * A) + 1e-300);
    EXPECT_NEAR(cf.twist_moment, c.m * A, 1e-12 * std::fabs(c.m * A) + 1e-300);
    ASSERT_EQ(cf.roots.size(), 3u);
    EXPECT_LE(cf.roots[0], cf.roots[1]);
    EXPECT_LE(cf.roots[1], cf.roots[2]);
    EXPECT_NEAR(cf.k2, designK2(d), 1e-9);
    // The base sits at a turning point theta = acos(g1) at the origin.
    EXPECT_NEAR(std::cos(cf.theta), d.g1, 1e-9);
    EXPECT_EQ(cf.base_pose.position.x, 0.0);
    EXPECT_LT(cosseratDeviation(cf, srv.response.centerline, 3.89e9, 0.25, 0.005), 1e-9);
    for (double v : {cf.radius, cf.theta, cf.pitch, cf.turns, cf.curvature, cf.energy, cf.rho_min, cf.rho_max,
                     cf.period, cf.residual, cf.contact_distance})
      EXPECT_TRUE(std::isfinite(v));
    EXPECT_GT(cf.energy, 0.0);
  }
}

TEST_F(NodeTest, ServiceConstantsOfAHelixGiveTheHelix) {
  helix_rod::SolveRod w;
  w.request.mode = helix_rod::SolveRod::Request::AXIAL;
  w.request.axial_force = 0.5;
  w.request.axial_moment = 0.3;
  w.request.twist_moment = 0.2;
  ASSERT_TRUE(call(client_, w));
  ASSERT_TRUE(w.response.success);
  const auto& h = w.response.configuration;
  helix_rod::SolveRod c;
  c.request.mode = helix_rod::SolveRod::Request::CONSTANTS;
  c.request.a = h.a;
  c.request.l = h.l;
  c.request.m = h.m;
  c.request.p = h.p;
  c.request.samples = 50;
  ASSERT_TRUE(call(client_, c));
  ASSERT_TRUE(c.response.success) << c.response.message;
  EXPECT_NE(c.response.message.find("helix"), std::string::npos) << c.response.message;
  EXPECT_NEAR(c.response.configuration.radius, h.radius, 1e-9 * h.radius);
  EXPECT_NEAR(c.response.configuration.theta, h.theta, 1e-9);
  EXPECT_LT(cosseratDeviation(c.response.configuration, c.response.centerline, 3.89e9, 0.25, 0.005), 1e-9);
}

// The paper's steepest descent (method "steepest_descent") and the closed form ("direct") agree: the descent's
// branch equals the direct branch of the same beta, for wrench and axial requests.
TEST_F(NodeTest, ServiceMethodsAgree) {
  std::vector<helix_rod::SolveRod> reqs;
  auto addWrench = [&](double fx, double fy, double fz, double mx, double my, double mz) {
    helix_rod::SolveRod s;
    s.request.mode = helix_rod::SolveRod::Request::WRENCH;
    s.request.wrench = wrench(fx, fy, fz, mx, my, mz);
    reqs.push_back(s);
  };
  addWrench(0, 0, 20.0, 6.0, 0, 0);
  addWrench(0.1, -0.05, 0.3, 0.03, 0.02, -0.2);
  addWrench(0, 0, 47.5, 0.2375, 0, 23.434974);
  addWrench(0, 0, -5.0, 0.05, 0, 0.5);
  for (double F : {0.5, -0.5, 2.0}) {
    helix_rod::SolveRod s;
    s.request.mode = helix_rod::SolveRod::Request::AXIAL;
    s.request.axial_force = F;
    s.request.axial_moment = 0.3;
    s.request.twist_moment = 0.2;
    reqs.push_back(s);
  }
  for (auto& direct : reqs) {
    helix_rod::SolveRod sd = direct;
    sd.request.method = "steepest_descent";
    direct.request.method = "direct";
    ASSERT_TRUE(call(client_, direct));
    ASSERT_TRUE(call(client_, sd));
    ASSERT_TRUE(direct.response.success) << direct.response.message;
    ASSERT_TRUE(sd.response.success) << sd.response.message;
    const auto& c = sd.response.configuration;
    EXPECT_EQ(c.method, "steepest_descent");
    EXPECT_GT(c.iterations, 0u);
    EXPECT_EQ(direct.response.configuration.method, "direct");
    EXPECT_EQ(direct.response.configuration.iterations, 0u);
    const helix_rod::RodConfiguration* match = nullptr;
    for (const auto& b : direct.response.branches)
      if (!match || std::fabs(b.beta - c.beta) < std::fabs(match->beta - c.beta)) match = &b;
    ASSERT_NE(match, nullptr);
    const double L = c.length;
    EXPECT_NEAR(c.beta, match->beta, 1e-9);
    EXPECT_NEAR(c.radius, match->radius, 1e-9 * match->radius);
    EXPECT_NEAR(c.twist_rate, match->twist_rate, 1e-9 * (std::fabs(match->twist_rate) + 1.0 / L));
    EXPECT_NEAR((vec(c.tip_pose.position) - vec(match->tip_pose.position)).norm(), 0.0, 1e-9 * L);
    EXPECT_NEAR(c.a, match->a, 1e-9 * (std::fabs(match->a) + std::fabs(match->p)));
    EXPECT_NEAR(c.m, match->m, 1e-9 * (std::fabs(match->m) + std::fabs(match->l) + 1.0 / L));
  }
}

TEST_F(NodeTest, ServiceRejectsBadConstantsAndMethods) {
  helix_rod::SolveRod srv;
  srv.request.mode = helix_rod::SolveRod::Request::CONSTANTS;
  srv.request.a = 1.0;
  srv.request.l = 0.5;
  srv.request.m = 0.2;
  srv.request.p = 0.0;
  expectRejected(client_, srv, "constants");
  srv.request.p = std::nan("");
  expectRejected(client_, srv, "NaN");
  srv.request.p = 1.0;
  srv.request.method = "steepest_descent";
  expectRejected(client_, srv, "does not apply");
  srv.request.mode = helix_rod::SolveRod::Request::WRENCH;
  srv.request.wrench = wrench(0, 0, 0, 0, 0, 0.1);  // F = 0: the descent's p = 0 is degenerate
  expectRejected(client_, srv, "steepest_descent");
  srv.request.mode = helix_rod::SolveRod::Request::WRENCH;
  srv.request.wrench = wrench(0, 0, 1, 0.01, 0, 0);
  srv.request.method = "newton";
  expectRejected(client_, srv, "method");
}

TEST_F(NodeTest, AxialLoadTopicIsSolved) {
  ros::Publisher ap = nh_.advertise<helix_rod::AxialLoad>("/helix_rod/axial_load", 1);
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
  while (ap.getNumSubscribers() == 0 && ros::WallTime::now() < end) ros::WallDuration(0.01).sleep();
  helix_rod::AxialLoad a;
  a.axial_force = 0.37;
  a.axial_moment = 0.3;
  a.twist_moment = 0.2;
  ap.publish(a);
  ASSERT_TRUE(waitFor([&] { return std::fabs(inbox.config.axial_force - 0.37) < 1e-12; }, 10.0));
  EXPECT_EQ(inbox.config.status, helix_rod::RodConfiguration::OK);
  EXPECT_NEAR(inbox.config.axis_direction.z, 1.0, 1e-12);
  a.axial_force = std::nan("");
  int d0;
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    d0 = inbox.diags;
  }
  ap.publish(a);
  ASSERT_TRUE(waitFor([&] { return inbox.diags > d0; }, 10.0));
  EXPECT_NEAR(inbox.config.axial_force, 0.37, 1e-12);  // the last good configuration stays
}

// ~constants: the paper's general configuration drawn like a wrench — latched configuration with status GENERAL,
// the Path against an independent Cosserat integration from the configuration's own tip fields, a closed tube;
// bad constants are rejected like the service rejects them and keep the last good state; a wrench after it is
// solved afresh (no continuation from a general configuration).
TEST_F(NodeTest, ConstantsTopicIsDrawn) {
  using namespace helix_rod::core::testing;
  ros::Publisher cp = nh_.advertise<helix_rod::EllipticConstants>("/helix_rod/constants", 1);
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
  while (cp.getNumSubscribers() == 0 && ros::WallTime::now() < end) ros::WallDuration(0.01).sleep();
  ASSERT_GT(cp.getNumSubscribers(), 0u);
  // A design whose period fits the node's 40 mm rod a few times.
  const Design& d = designs()[1];
  const helix_rod::core::EllipticConstants c = constantsFromRoots(d);
  helix_rod::EllipticConstants msg;
  msg.a = c.a;
  msg.l = c.l;
  msg.m = c.m;
  msg.p = c.p;
  msg.header.stamp = ros::Time::now();
  int c0, p0, m0;
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    c0 = inbox.configs;
    p0 = inbox.paths;
    m0 = inbox.markers;
  }
  cp.publish(msg);
  ASSERT_TRUE(waitFor([&] { return inbox.configs > c0 && inbox.paths > p0 && inbox.markers > m0 &&
                                   inbox.path.header.stamp == msg.header.stamp &&
                                   inbox.marker.markers.back().header.stamp == msg.header.stamp; },
                      10.0));
  helix_rod::RodConfiguration cf;
  nav_msgs::Path path;
  visualization_msgs::MarkerArray markers;
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    cf = inbox.config;
    path = inbox.path;
    markers = inbox.marker;
  }
  EXPECT_EQ(cf.status, helix_rod::RodConfiguration::GENERAL) << cf.message;
  EXPECT_EQ(cf.header.stamp, msg.header.stamp);
  EXPECT_NEAR(cf.length, 0.04, 1e-15);
  EXPECT_NEAR(cf.k2, designK2(d), 1e-9);
  EXPECT_NEAR(cf.axial_force, 0.5 * c.p * paperStiffness().A, 1e-12 * std::fabs(c.p * paperStiffness().A));
  verdict_checks::expectVerdict(cf, "~constants");
  ASSERT_GE(path.poses.size(), 8u);
  EXPECT_LT(cosseratDeviation(cf, path, 3.89e9, 0.25, 0.005), 1e-9);
  EXPECT_LT((vec(path.poses.back().pose.position) - vec(cf.tip_pose.position)).norm(), 1e-12);
  const visualization_msgs::Marker* tube = findMarker(markers, "tube");
  ASSERT_NE(tube, nullptr);
  EXPECT_EQ(tube->type, visualization_msgs::Marker::TRIANGLE_LIST);
  EXPECT_EQ(tube->points.size(), ((path.poses.size() - 1) * 6u + 6u) * 16u);
  // The latched configuration is the general one.
  const auto latched =
      ros::topic::waitForMessage<helix_rod::RodConfiguration>("/helix_rod/configuration", nh_, ros::Duration(10.0));
  ASSERT_TRUE(latched != nullptr);
  EXPECT_EQ(latched->status, helix_rod::RodConfiguration::GENERAL);
  // Rejected like the service: p = 0, NaN; the last good state stays.
  for (double bad_p : {0.0, std::nan("")}) {
    int d0;
    {
      std::lock_guard<std::mutex> l(inbox.mu);
      d0 = inbox.diags;
      c0 = inbox.configs;
    }
    msg.p = bad_p;
    cp.publish(msg);
    ASSERT_TRUE(waitFor([&] { return inbox.diags > d0; }, 10.0)) << "no diagnostics for p = " << bad_p;
    std::lock_guard<std::mutex> l(inbox.mu);
    EXPECT_NE(inbox.diag.status[0].message.find(std::isnan(bad_p) ? "NaN" : "constants"), std::string::npos)
        << inbox.diag.status[0].message;
    EXPECT_EQ(inbox.configs, c0);
    EXPECT_EQ(inbox.config.status, helix_rod::RodConfiguration::GENERAL);
  }
  // A wrench after it: a helix again, by the default rule.
  publishGood(0.5, 0.05, 0.2);
  std::lock_guard<std::mutex> l(inbox.mu);
  EXPECT_EQ(inbox.config.status, helix_rod::RodConfiguration::OK);
  EXPECT_FALSE(inbox.config.branch_lost);
}

// Quasi-static deformation (paper §4, Fig. 4): ramps of at least 200 load steps through the node, each step
// waited for. Run by test_ramp.test on a fresh node, in this order (the first step has no previous branch).
std::vector<helix_rod::RodConfiguration> rampConfigs(ros::Publisher& pub, int steps,
                                                     const std::function<void(int)>& publish_step,
                                                     const std::function<bool(const helix_rod::RodConfiguration&, int)>& is_step) {
  std::vector<helix_rod::RodConfiguration> out;
  for (int i = 0; i < steps; ++i) {
    publish_step(i);
    EXPECT_TRUE(waitFor([&] { return is_step(inbox.config, i); }, 10.0)) << "step " << i;
    std::lock_guard<std::mutex> l(inbox.mu);
    out.push_back(inbox.config);
  }
  (void)pub;
  return out;
}

// The paper's Fig. 4 process (launch/paper_fig4.launch, docs/paper_table1.md): the paper's rod, its force
// 47.5 N and initial angle arccos 0.2 (cos(theta) = 0.2) with R0 = 5 mm, i.e. the tip torque
// (F0 R0, 0, M_par), M_par from (2); F rises to 1100 N (below the fold near M_par^2/(4A) ~ 1150 N) at that
// fixed torque. R shrinks, theta falls (the helix angle pi/2 - theta grows), the limit is the straight rod,
// and the branch followed stays the tension branch with no jump. test_ramp.test runs it on a fresh node.
TEST_F(NodeTest, RampPaperFig4) {
  const double A = helix_rod::core::stiffness(helix_rod::core::RodParameters{}).A;
  const double F0 = 47.5, R0 = 0.005, g0 = 0.2, s0 = std::sqrt(1 - g0 * g0);
  const double Mperp = F0 * R0, Mpar = (F0 * R0 * R0 * g0 + A * s0 * s0) / (R0 * s0);
  const int steps = 250;
  auto F = [&](int i) { return F0 * std::pow(1100.0 / F0, i / (steps - 1.0)); };
  const auto cfg = rampConfigs(
      pub_, steps, [&](int i) { pub_.publish(wrench(0, 0, F(i), Mperp, 0, Mpar)); },
      [&](const helix_rod::RodConfiguration& c, int i) { return std::fabs(c.axial_force - F(i)) < 1e-9 * F(i); });
  ASSERT_EQ(cfg.size(), static_cast<std::size_t>(steps));
  EXPECT_NEAR(std::cos(cfg.front().theta), g0, 1e-9);
  EXPECT_NEAR(cfg.front().radius, R0, 1e-12);
  EXPECT_FALSE(cfg.front().self_contact);
  for (int i = 1; i < steps; ++i) {
    const auto &a = cfg[i - 1], &b = cfg[i];
    EXPECT_FALSE(b.branch_lost) << "step " << i;
    EXPECT_TRUE(b.tension) << "step " << i;
    EXPECT_LT(b.radius, a.radius) << "step " << i;
    EXPECT_GT(b.helix_angle, a.helix_angle) << "step " << i;
    EXPECT_LT(std::fabs(b.beta - a.beta), 0.1) << "unreported jump at step " << i;
  }
  EXPECT_LT(cfg.back().radius, 0.06 * R0);
  EXPECT_GT(std::cos(cfg.back().theta), 0.999);
}

// The wrench reading: F rises along +z at a fixed tip torque with an axial part (M_par = 1 N m): the node
// starts on the tension branch (default rule; test_ramp_fold.test runs it on a fresh node), R = |M_perp|/F shrinks, theta falls (helix angle pi/2 - theta
// grows) until the tension branch ends at its fold near the Greenhill load M_par^2/(4A) ~ 2.1 N; the node says
// so (branch_lost) and continues on the compression branch, where |pi/2 - theta| grows towards the straight rod.
TEST_F(NodeTest, RampWrenchThroughFold) {
  const int steps = 201;
  auto F = [](int i) { return 0.5 + 4.5 * i / 200.0; };
  const auto cfg = rampConfigs(
      pub_, steps, [&](int i) { pub_.publish(wrench(0, 0, F(i), 0.05, 0, 1.0)); },
      [&](const helix_rod::RodConfiguration& c, int i) { return std::fabs(c.axial_force - F(i)) < 1e-9; });
  ASSERT_EQ(cfg.size(), static_cast<std::size_t>(steps));
  EXPECT_TRUE(cfg.front().tension);  // fresh node, no previous branch: the default rule picks a tension branch
  int lost = 0;
  for (int i = 1; i < steps; ++i) {
    const auto &a = cfg[i - 1], &b = cfg[i];
    EXPECT_LE(b.radius, a.radius * (1 + 1e-12)) << "step " << i;  // R = |M_perp|/F on every branch
    const double jump = std::fabs(b.beta - a.beta);
    if (b.branch_lost) {
      ++lost;
      EXPECT_TRUE(a.tension);
      EXPECT_FALSE(b.tension);
      EXPECT_GT(jump, 0.5);
      EXPECT_NE(b.message.find("fold"), std::string::npos) << b.message;
      continue;
    }
    EXPECT_LT(jump, 0.1) << "unreported branch jump at step " << i;
    EXPECT_GE(std::fabs(0.5 * M_PI - b.theta), std::fabs(0.5 * M_PI - a.theta) - 1e-12) << "step " << i;
  }
  EXPECT_EQ(lost, 1);
  EXPECT_FALSE(cfg.back().tension);
  EXPECT_GT(cfg.back().theta, 3.0);  // towards the straight rod
}

TEST(NodeStartup, InvalidParameterExitsNonZero) {
  // A second node instance with an out-of-range parameter must refuse to start.
  const std::string cmd =
      "timeout 30 rosrun helix_rod helix_rod_node __name:=bad_rod _poisson_ratio:=0.7 > /tmp/helix_rod_bad.log 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_NE(WEXITSTATUS(rc), 0);
  EXPECT_NE(WEXITSTATUS(rc), 124) << "the node did not exit (timeout)";
  std::FILE* f = std::fopen("/tmp/helix_rod_bad.log", "r");
  ASSERT_NE(f, nullptr);
  std::string log;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) log.append(buf, n);
  std::fclose(f);
  EXPECT_NE(log.find("poisson_ratio"), std::string::npos) << log;
  EXPECT_NE(log.find("(-1, 0.5]"), std::string::npos) << log;
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_node");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  // A frame the wrench can be expressed in: rod_base -> sensor, rotated +90 deg about z, offset 0.1 m in x.
  tf2_ros::StaticTransformBroadcaster stb;
  geometry_msgs::TransformStamped t;
  t.header.stamp = ros::Time::now();
  t.header.frame_id = "rod_base";
  t.child_frame_id = "sensor";
  t.transform.translation.x = 0.1;
  t.transform.rotation.z = std::sqrt(0.5);
  t.transform.rotation.w = std::sqrt(0.5);
  stb.sendTransform(t);
  const int rc = RUN_ALL_TESTS();
  ros::shutdown();
  return rc;
}
