// rostest: 4 clients call ~solve 1000 times each, in parallel threads, each with its own (persistent)
// ros::ServiceClient. Every answer must be success and belong to its own request: the calls alternate an
// AXIAL request (compared with the client's first answer: radius, theta, axial force, twist moment) and a
// WRENCH request whose radius is known from the physics, R = |M_perp| / |F|. The loads differ per client
// by far more than the tolerance, so a crossed answer would fail.
// Parameters (private): clients (4), calls (1000).
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "helix_rod/SolveRod.h"
#include "node_load_util.h"

namespace {

using Clock = std::chrono::steady_clock;

struct ClientLoad {
  double F, M_par, M3;  // AXIAL
  double fz, mx;        // WRENCH: force along z, torque about x (perpendicular): R = mx / fz
};

ClientLoad loadOf(int i) { return {0.5 + 0.25 * i, 0.3 + 0.05 * i, 0.2 - 0.03 * i, 20.0 + 5.0 * i, 6.0 - 0.5 * i}; }

struct ClientResult {
  int calls = 0, transport_failures = 0, unsuccessful = 0, wrong = 0;
  std::string first_error;
  std::vector<double> rtt;
  double radius_axial = 0.0, radius_wrench = 0.0;
};

bool close(double a, double b, double rel) { return std::fabs(a - b) <= rel * std::max(std::fabs(a), std::fabs(b)) + 1e-15; }

void runClient(int id, int calls, ClientResult* out, std::atomic<int>* ready, int nclients) {
  ros::NodeHandle nh;
  ros::ServiceClient c = nh.serviceClient<helix_rod::SolveRod>("/helix_rod/solve", true);
  const ClientLoad L = loadOf(id);
  helix_rod::SolveRod axial;
  axial.request.mode = helix_rod::SolveRod::Request::AXIAL;
  axial.request.axial_force = L.F;
  axial.request.axial_moment = L.M_par;
  axial.request.twist_moment = L.M3;
  axial.request.samples = 3;
  helix_rod::SolveRod wrench;
  wrench.request.mode = helix_rod::SolveRod::Request::WRENCH;
  wrench.request.wrench.wrench.force.z = L.fz;
  wrench.request.wrench.wrench.torque.x = L.mx;
  wrench.request.samples = 3;
  const double R_wrench = std::fabs(L.mx) / std::fabs(L.fz);

  auto fail = [&](const std::string& why) {
    ++out->wrong;
    if (out->first_error.empty()) out->first_error = "client " + std::to_string(id) + ": " + why;
  };

  // The reference for the AXIAL request: this client's first answer.
  helix_rod::SolveRod first = axial;
  if (!c.call(first) || !first.response.success) {
    fail("first AXIAL call failed: " + first.response.message);
    return;
  }
  const helix_rod::RodConfiguration ref = first.response.configuration;
  out->radius_axial = ref.radius;
  out->radius_wrench = R_wrench;
  // Start all clients together.
  ++*ready;
  while (*ready < nclients && ros::ok()) std::this_thread::yield();

  for (int k = 0; k < calls && ros::ok(); ++k) {
    const bool is_axial = (k % 2) == 0;
    helix_rod::SolveRod srv = is_axial ? axial : wrench;
    const auto t0 = Clock::now();
    const bool called = c.call(srv);
    out->rtt.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    ++out->calls;
    if (!called) {
      ++out->transport_failures;
      if (out->first_error.empty()) out->first_error = "client " + std::to_string(id) + ": call() failed";
      if (!c.isValid()) c = nh.serviceClient<helix_rod::SolveRod>("/helix_rod/solve", true);
      continue;
    }
    const helix_rod::RodConfiguration& cfg = srv.response.configuration;
    if (!srv.response.success) {
      ++out->unsuccessful;
      if (out->first_error.empty()) out->first_error = "client " + std::to_string(id) + ": " + srv.response.message;
      continue;
    }
    if (is_axial) {
      if (!close(cfg.radius, ref.radius, 1e-12) || !close(cfg.theta, ref.theta, 1e-12) ||
          !close(cfg.axial_force, L.F, 1e-12) || !close(cfg.twist_moment, ref.twist_moment, 1e-12))
        fail("AXIAL answer R = " + std::to_string(cfg.radius) + " theta = " + std::to_string(cfg.theta) +
             " F = " + std::to_string(cfg.axial_force) + ", expected R = " + std::to_string(ref.radius) +
             " theta = " + std::to_string(ref.theta) + " F = " + std::to_string(L.F));
    } else {
      if (!close(cfg.radius, R_wrench, 1e-9) || !close(std::fabs(cfg.axial_force), L.fz, 1e-9))
        fail("WRENCH answer R = " + std::to_string(cfg.radius) + " |F| = " + std::to_string(cfg.axial_force) +
             ", expected R = |M_perp|/|F| = " + std::to_string(R_wrench) + " |F| = " + std::to_string(L.fz));
    }
  }
}

TEST(Concurrency, ParallelClientsGetTheirOwnCorrectAnswers) {
  ros::NodeHandle pnh("~");
  const int nclients = pnh.param("clients", 4);
  const int calls = pnh.param("calls", 1000);
  ASSERT_TRUE(ros::service::waitForService("/helix_rod/solve", ros::Duration(30.0)));
  const int pid = load_util::nodePid("/helix_rod");

  // Distinct per client, by far more than the tolerances.
  for (int i = 0; i < nclients; ++i)
    for (int j = 0; j < i; ++j) ASSERT_GT(std::fabs(loadOf(i).mx / loadOf(i).fz - loadOf(j).mx / loadOf(j).fz), 1e-3);

  std::vector<ClientResult> res(nclients);
  std::vector<std::thread> threads;
  std::atomic<int> ready{0};
  const double cpu0 = pid > 0 ? load_util::cpuSeconds(pid) : 0.0;
  const auto t0 = Clock::now();
  for (int i = 0; i < nclients; ++i) threads.emplace_back(runClient, i, calls, &res[i], &ready, nclients);
  for (auto& t : threads) t.join();
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const double cpu1 = pid > 0 ? load_util::cpuSeconds(pid) : 0.0;

  std::vector<double> all;
  int total = 0;
  for (int i = 0; i < nclients; ++i) {
    const ClientResult& r = res[i];
    all.insert(all.end(), r.rtt.begin(), r.rtt.end());
    total += r.calls;
    std::printf("[concurrency] client %d: %d calls, %d transport failures, %d unsuccessful, %d wrong; "
                "R_axial = %.6g m, R_wrench = %.6g m; p50 %.3f ms p99 %.3f ms\n",
                i, r.calls, r.transport_failures, r.unsuccessful, r.wrong, r.radius_axial, r.radius_wrench,
                load_util::quantile(r.rtt, 0.5) * 1e3, load_util::quantile(r.rtt, 0.99) * 1e3);
    EXPECT_EQ(r.calls, calls) << r.first_error;
    EXPECT_EQ(r.transport_failures, 0) << r.first_error;
    EXPECT_EQ(r.unsuccessful, 0) << r.first_error;
    EXPECT_EQ(r.wrong, 0) << r.first_error;
  }
  std::printf("[concurrency] %d calls by %d clients in %.2f s: %.0f calls/s; round trip p50 %.3f ms p99 %.3f ms "
              "max %.3f ms; node CPU %.2f s\n",
              total, nclients, wall, total / wall, load_util::quantile(all, 0.5) * 1e3,
              load_util::quantile(all, 0.99) * 1e3, load_util::quantile(all, 1.0) * 1e3, cpu1 - cpu0);
  std::fflush(stdout);
  ::testing::Test::RecordProperty("calls_per_second", std::to_string(total / wall));
  ::testing::Test::RecordProperty("rtt_p50_ms", std::to_string(load_util::quantile(all, 0.5) * 1e3));
  EXPECT_EQ(total, nclients * calls);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_concurrency");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
