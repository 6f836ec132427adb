#include "helix_rod/util.h"

#include <sstream>

namespace helix_rod::core {

std::string num(double v, int digits) {
  std::ostringstream os;
  os.precision(digits);
  os << v;
  return os.str();
}

std::string vecText(const Vec3& v) { return "(" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + ")"; }

std::string poseText(const Pose& p) {
  const Quat& q = p.orientation;
  return "position " + vecText(p.position) + " m, orientation (x, y, z, w) = (" + num(q.x()) + ", " + num(q.y()) +
         ", " + num(q.z()) + ", " + num(q.w()) + ")";
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace helix_rod::core
