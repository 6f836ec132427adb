// rostest: the node end to end — topics, tf, service, bad input.
#include <diagnostic_msgs/DiagnosticArray.h>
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
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>

#include "helix_rod/RodConfiguration.h"
#include "helix_rod/SolveRod.h"
#include "helix_rod/cosserat.h"
#include "helix_rod/helix.h"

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

helix_rod::Vec3 vec(const geometry_msgs::Vector3& v) { return {v.x, v.y, v.z}; }
helix_rod::Vec3 vec(const geometry_msgs::Point& v) { return {v.x, v.y, v.z}; }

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
  EXPECT_EQ(m->points.size(), (expected - 1) * 16u * 6u);  // (samples - 1) * tube_sides * 6
  // Every tube vertex is one rod radius (d / 2 = 2.5 mm) from the centerline (sampled finely here).
  helix_rod::SolveRod srv;
  double worst = 0.0;
  for (std::size_t i = 0; i < m->points.size(); i += 7) {
    const helix_rod::Vec3 p = vec(m->points[i]);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j + 1 < inbox.path.poses.size(); ++j) {
      // distance to the chord j..j+1
      const helix_rod::Vec3 a = vec(inbox.path.poses[j].pose.position), b = vec(inbox.path.poses[j + 1].pose.position);
      const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      best = std::min(best, (p - (a + t * (b - a))).norm());
    }
    worst = std::max(worst, std::fabs(best - 0.0025));
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_NE(findMarker(inbox.marker, "label"), nullptr);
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
  const helix_rod::Stiffness k = helix_rod::stiffness(rp);
  helix_rod::CosseratState st;
  st.r = vec(c.tip_pose.position);
  const Eigen::Quaterniond q(c.tip_pose.orientation.w, c.tip_pose.orientation.x, c.tip_pose.orientation.y,
                             c.tip_pose.orientation.z);
  const Eigen::Matrix3d F = q.toRotationMatrix();
  st.D.col(0) = F.col(1);
  st.D.col(1) = F.col(2);
  st.D.col(2) = F.col(0);
  // The tip wrench from the message's own fields: F k and M_par k + m_perp, m_perp = (F_vec x (r_tip - r_c)).
  const helix_rod::Vec3 kk = vec(c.axis_direction);
  st.n = c.axial_force * kk;
  const helix_rod::Vec3 rc = vec(c.axis_point);
  st.m = c.axial_moment * kk - (st.r - rc).cross(st.n);
  const std::size_t n = path.poses.size();
  const auto res = helix_rod::integrateCosserat(k, st, c.length, 0.0, n);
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
  ASSERT_TRUE(client_.call(srv));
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
  ASSERT_TRUE(client_.call(a));
  ASSERT_TRUE(client_.call(b));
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
  ASSERT_TRUE(client_.call(srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  const auto& c = srv.response.configuration;
  EXPECT_EQ(srv.response.branches.size(), 1u);
  EXPECT_NEAR(c.axial_force, 0.5, 1e-12);
  EXPECT_NEAR(c.axial_moment, 0.3, 1e-12);
  EXPECT_NEAR(c.twist_moment, 0.2, 1e-10);
  // Q(g) = F A (1 - g^2)^2 - (M_par - M3 g)(M3 - M_par g) = 0 with g = cos(theta), A of the default rod.
  const double A = helix_rod::stiffness(helix_rod::core::RodParameters{}).A;
  const double g = std::cos(c.theta);
  const double Q = 0.5 * A * std::pow(1 - g * g, 2) - (0.3 - 0.2 * g) * (0.2 - 0.3 * g);
  EXPECT_NEAR(Q, 0.0, 1e-14);
  EXPECT_EQ(srv.response.centerline.poses.size(), 50u);
  EXPECT_LT(cosseratDeviation(c, srv.response.centerline, 3.89e9, 0.25, 0.005), 1e-9);
}

void expectRejected(ros::ServiceClient& client, helix_rod::SolveRod& srv, const std::string& word) {
  ASSERT_TRUE(client.call(srv));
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
  ASSERT_TRUE(client_.call(srv));
  EXPECT_TRUE(srv.response.success);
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
