// rostest: a flood of wrenches (10 kHz for 10 s, or as fast as this publisher manages: the achieved rate is
// printed and must be at least 2 kHz). Checks that during the flood the node keeps answering ~solve (round
// trip within a generous factor of idle), that it keeps only the newest wrench (the latched ~configuration
// after the flood is the LAST wrench sent: same stamp, same force), and that its resident memory (VmRSS, pid
// via the slave API getPid) does not grow between warm-up and the end.
// Parameters (private): rate (Hz, 10000), duration (s, 10), rtt_factor (10), rtt_floor (s, 0.005),
// rss_growth_kb (4096), warmup (s, 3), draw (subscribe ~centerline and ~markers, true), call_during_flood (true).
#include <geometry_msgs/WrenchStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <thread>
#include <vector>

#include "helix_rod/RodConfiguration.h"
#include "helix_rod/SolveRod.h"
#include "node_load_util.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Inbox {
  std::mutex mu;
  long configs = 0, paths = 0, markers = 0;
  helix_rod::RodConfiguration last;
} inbox;

void onConfig(const helix_rod::RodConfiguration::ConstPtr& m) {
  std::lock_guard<std::mutex> l(inbox.mu);
  inbox.last = *m;
  ++inbox.configs;
}
void onPath(const nav_msgs::Path::ConstPtr&) {
  std::lock_guard<std::mutex> l(inbox.mu);
  ++inbox.paths;
}
void onMarkers(const visualization_msgs::MarkerArray::ConstPtr&) {
  std::lock_guard<std::mutex> l(inbox.mu);
  ++inbox.markers;
}

double sec(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

helix_rod::SolveRod solveRequest() {
  helix_rod::SolveRod srv;
  srv.request.mode = helix_rod::SolveRod::Request::WRENCH;
  srv.request.wrench.wrench.force.z = 20.0;
  srv.request.wrench.wrench.torque.x = 6.0;
  return srv;
}

/// Round trips of @p n calls spaced by @p gap seconds; false entries are counted in @p failures.
std::vector<double> serviceRtts(ros::ServiceClient& c, int n, double gap, int* failures,
                                const std::atomic<bool>* stop = nullptr) {
  std::vector<double> rtt;
  for (int i = 0; (n < 0 || i < n) && ros::ok() && !(stop && *stop); ++i) {
    helix_rod::SolveRod srv = solveRequest();
    const auto t0 = Clock::now();
    const bool ok = c.call(srv) && srv.response.success;
    rtt.push_back(sec(Clock::now() - t0));
    if (!ok) ++*failures;
    if (gap > 0) std::this_thread::sleep_for(std::chrono::duration<double>(gap));
  }
  return rtt;
}

struct FloodResult {
  long sent = 0;
  double seconds = 0.0;
  double last_fz = 0.0;
  ros::Time last_stamp;
};

/// Publishes at @p rate for @p duration s in batches every millisecond (no busy wait); force z rises
/// strictly, so the last wrench is the one with the largest force.
FloodResult flood(ros::Publisher& pub, double rate, double duration, long* counter) {
  FloodResult r;
  geometry_msgs::WrenchStamped w;
  w.header.frame_id = "rod_base";
  w.wrench.torque.x = 6.0;
  const auto t0 = Clock::now();
  auto next = t0;
  const auto tick = std::chrono::milliseconds(1);
  const double per_tick = rate * 1e-3;
  double due = 0.0;
  while (ros::ok()) {
    const double el = sec(Clock::now() - t0);
    if (el >= duration) break;
    due += per_tick;
    while (r.sent < static_cast<long>(due)) {
      ++*counter;
      w.header.stamp = ros::Time::now();
      w.wrench.force.z = 10.0 + 1e-4 * static_cast<double>(*counter);
      pub.publish(w);
      r.last_fz = w.wrench.force.z;
      r.last_stamp = w.header.stamp;
      ++r.sent;
    }
    next += tick;
    std::this_thread::sleep_until(next);
  }
  r.seconds = sec(Clock::now() - t0);
  return r;
}

TEST(Flood, NodeStaysResponsiveKeepsNewestAndDoesNotGrow) {
  ros::NodeHandle nh, pnh("~");
  const double rate = pnh.param("rate", 10000.0);
  const double duration = pnh.param("duration", 10.0);
  const double rtt_factor = pnh.param("rtt_factor", 10.0);
  const double rtt_floor = pnh.param("rtt_floor", 0.005);
  const int rss_growth_kb = pnh.param("rss_growth_kb", 4096);
  const double warmup = pnh.param("warmup", 3.0);

  ros::AsyncSpinner spinner(1);
  spinner.start();
  ros::Publisher pub = nh.advertise<geometry_msgs::WrenchStamped>("/helix_rod/wrench", 100);
  std::vector<ros::Subscriber> subs;
  subs.push_back(nh.subscribe("/helix_rod/configuration", 1000, onConfig));
  // The heaviest case (param draw, default true): someone (rviz) draws path and tube, so the node builds both
  // for each wrench.
  if (pnh.param("draw", true)) {
    subs.push_back(nh.subscribe("/helix_rod/centerline", 10, onPath));
    subs.push_back(nh.subscribe("/helix_rod/markers", 10, onMarkers));
  }
  const bool call_during_flood = pnh.param("call_during_flood", true);
  ros::ServiceClient client = nh.serviceClient<helix_rod::SolveRod>("/helix_rod/solve", true);
  ASSERT_TRUE(ros::service::waitForService("/helix_rod/solve", ros::Duration(30.0)));
  client = nh.serviceClient<helix_rod::SolveRod>("/helix_rod/solve", true);
  const auto wait_end = Clock::now() + std::chrono::seconds(10);
  while (pub.getNumSubscribers() == 0 && Clock::now() < wait_end) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GT(pub.getNumSubscribers(), 0u);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  const int pid = load_util::nodePid("/helix_rod");
  ASSERT_GT(pid, 0) << "getPid of /helix_rod failed";

  // Warm-up: a flood and service calls, so that buffers and caches reach their working size. It must outlast
  // the 10 s cache of the node's tf2 buffer: the node's own TransformListener receives the tip/axis transforms
  // the node broadcasts for every wrench and keeps 10 s of them (about 5-7 MB at a 10 kHz flood; bounded,
  // it levels off after 10 s; with publish_tf:=false the growth is below 0.1 MB).
  long counter = 0;
  int failures = 0;
  flood(pub, rate, warmup, &counter);
  serviceRtts(client, 100, 0.0, &failures);
  const long rss_warm = load_util::rssKb(pid);
  ASSERT_GT(rss_warm, 0);

  // Idle service round trip.
  const std::vector<double> idle = serviceRtts(client, 300, 0.002, &failures);
  ASSERT_EQ(failures, 0);

  // The flood, with a second (persistent) client calling the service all along.
  long c0;
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    c0 = inbox.configs;
  }
  const double cpu0 = load_util::cpuSeconds(pid);
  std::atomic<bool> stop{false};
  std::vector<double> busy;
  int busy_failures = 0;
  std::thread caller([&] {
    if (!call_during_flood) return;
    ros::ServiceClient c = nh.serviceClient<helix_rod::SolveRod>("/helix_rod/solve", true);
    busy = serviceRtts(c, -1, 0.002, &busy_failures, &stop);
  });
  std::vector<long> rss_series;  // VmRSS every second of the flood: a leak grows steadily, a working set levels off
  std::thread monitor([&] {
    auto next = Clock::now();
    while (!stop) {
      rss_series.push_back(load_util::rssKb(pid));
      next += std::chrono::seconds(1);
      while (!stop && Clock::now() < next) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const FloodResult fr = flood(pub, rate, duration, &counter);
  stop = true;
  caller.join();
  monitor.join();
  const double cpu1 = load_util::cpuSeconds(pid);

  // Newest wins: the last configuration received (and the latched one) is the last wrench sent.
  const auto settle_end = Clock::now() + std::chrono::seconds(10);
  bool got_last = false;
  while (Clock::now() < settle_end && !got_last) {
    {
      std::lock_guard<std::mutex> l(inbox.mu);
      got_last = inbox.last.header.stamp == fr.last_stamp;
    }
    if (!got_last) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // nothing older may come after it
  long processed;
  helix_rod::RodConfiguration last_seen;
  {
    std::lock_guard<std::mutex> l(inbox.mu);
    processed = inbox.configs - c0;
    last_seen = inbox.last;
  }
  // A fresh subscriber gets the latched message.
  helix_rod::RodConfiguration::ConstPtr latched = ros::topic::waitForMessage<helix_rod::RodConfiguration>(
      "/helix_rod/configuration", nh, ros::Duration(10.0));
  const long rss_end = load_util::rssKb(pid);

  const double achieved = static_cast<double>(fr.sent) / fr.seconds;
  const double idle50 = load_util::quantile(idle, 0.5), idle99 = load_util::quantile(idle, 0.99);
  const double busy50 = load_util::quantile(busy, 0.5), busy99 = load_util::quantile(busy, 0.99);
  std::printf(
      "\n[flood] sent %ld wrenches in %.2f s: %.0f Hz achieved (target %.0f Hz); node solved and published %ld "
      "(%.1f%%, %.0f Hz)\n"
      "[flood] node CPU during the flood: %.2f s of %.2f s wall = %.0f%% of one core\n"
      "[flood] ~solve round trip idle p50 %.3f ms p99 %.3f ms (n=%zu); during flood p50 %.3f ms p99 %.3f ms "
      "max %.3f ms (n=%zu, %d failed); p50 ratio %.2f\n"
      "[flood] VmRSS after warm-up %ld kB, at the end %ld kB (%+ld kB)\n"
      "[flood] last wrench sent fz = %.4f stamp %.6f; last configuration axial_force = %.4f stamp %.6f\n",
      fr.sent, fr.seconds, achieved, rate, processed, 100.0 * processed / std::max<long>(1, fr.sent),
      processed / fr.seconds, cpu1 - cpu0, fr.seconds, 100.0 * (cpu1 - cpu0) / fr.seconds, idle50 * 1e3,
      idle99 * 1e3, idle.size(), busy50 * 1e3, busy99 * 1e3, load_util::quantile(busy, 1.0) * 1e3, busy.size(),
      busy_failures, busy50 / idle50, rss_warm, rss_end, rss_end - rss_warm, fr.last_fz, fr.last_stamp.toSec(),
      last_seen.axial_force, last_seen.header.stamp.toSec());
  std::printf("[flood] VmRSS each second of the flood [kB]:");
  for (long r : rss_series) std::printf(" %ld", r);
  std::printf("\n");
  std::fflush(stdout);
  ::testing::Test::RecordProperty("achieved_rate_hz", std::to_string(achieved));
  ::testing::Test::RecordProperty("processed", std::to_string(processed));
  ::testing::Test::RecordProperty("rtt_idle_p50_ms", std::to_string(idle50 * 1e3));
  ::testing::Test::RecordProperty("rtt_flood_p50_ms", std::to_string(busy50 * 1e3));
  ::testing::Test::RecordProperty("rtt_flood_p99_ms", std::to_string(busy99 * 1e3));
  ::testing::Test::RecordProperty("rss_growth_kb", std::to_string(rss_end - rss_warm));

  EXPECT_GE(achieved, 2000.0) << "the publisher did not manage a flood";
  // Responsive: every call answered, the typical round trip within a generous factor of idle.
  EXPECT_EQ(busy_failures, 0);
  if (call_during_flood) {
    EXPECT_GE(busy.size(), 50u);
  }
  if (call_during_flood) {
    EXPECT_LE(busy50, rtt_factor * idle50 + rtt_floor);
    EXPECT_LE(load_util::quantile(busy, 1.0), 1.0) << "a call took more than a second";
  }
  // Latest wins.
  EXPECT_TRUE(got_last) << "the last wrench sent never came out as a configuration";
  EXPECT_EQ(last_seen.header.stamp, fr.last_stamp);
  EXPECT_NEAR(last_seen.axial_force, fr.last_fz, 1e-9 * fr.last_fz);
  ASSERT_TRUE(latched != nullptr);
  EXPECT_EQ(latched->header.stamp, fr.last_stamp);
  EXPECT_NEAR(latched->axial_force, fr.last_fz, 1e-9 * fr.last_fz);
  EXPECT_EQ(latched->status, helix_rod::RodConfiguration::OK);
  EXPECT_LT(processed, fr.sent + 1);
  // No growth. Under AddressSanitizer (the CI's sanitizer job) freed memory is held in ASan's quarantine (up
  // to 256 MB), so the resident size says nothing there; the optimised build checks it.
#if defined(__SANITIZE_ADDRESS__)
  std::printf("[flood] VmRSS growth %ld kB not checked: built with AddressSanitizer\n",
              static_cast<long>(rss_end - rss_warm));
#else
  EXPECT_LE(rss_end - rss_warm, rss_growth_kb);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_flood");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
