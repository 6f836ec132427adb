// Helpers shared by the node load rostests (test_flood.cpp, test_concurrency.cpp): the node's pid via the
// ROS slave API (getPid), its resident memory and CPU time from /proc, percentiles.
#pragma once

#include <ros/network.h>
#include <ros/ros.h>
#include <xmlrpcpp/XmlRpc.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace load_util {

/// The pid of ROS node @p node (e.g. "/helix_rod"): master lookupNode, then getPid on the node's XML-RPC URI.
inline int nodePid(const std::string& node) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  args[1] = node;
  if (!ros::master::execute("lookupNode", args, result, payload, false)) return -1;
  if (result.getType() != XmlRpc::XmlRpcValue::TypeArray || int(result[0]) != 1) return -1;
  const std::string uri = result[2];
  std::string host;
  uint32_t port = 0;
  if (!ros::network::splitURI(uri, host, port)) return -1;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue a, r;
  a[0] = ros::this_node::getName();
  if (!client.execute("getPid", a, r) || r.getType() != XmlRpc::XmlRpcValue::TypeArray || int(r[0]) != 1) return -1;
  return int(r[2]);
}

/// VmRSS of @p pid in kB (-1 if unreadable).
inline long rssKb(int pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

/// utime + stime of @p pid in seconds (fields 14 and 15 of /proc/<pid>/stat).
inline double cpuSeconds(int pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t close = s.rfind(')');  // the command name may contain spaces
  if (close == std::string::npos) return -1.0;
  std::istringstream is(s.substr(close + 2));
  std::vector<std::string> fields;
  std::string x;
  while (is >> x) fields.push_back(x);
  // fields[0] is field 3 (state): utime is field 14 -> index 11, stime field 15 -> index 12.
  if (fields.size() < 13) return -1.0;
  return (std::stod(fields[11]) + std::stod(fields[12])) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

/// The q-quantile (0..1) of @p v, nearest rank.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  return v[i];
}

}  // namespace load_util
