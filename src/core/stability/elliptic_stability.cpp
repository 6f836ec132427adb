#include "helix_rod/stability/elliptic_stability.h"

namespace helix_rod::core {

StateEvaluator ellipticEvaluator(const EllipticCurve& curve) {
  return [curve](double s) {
    const EllipticPoint pt = evaluateAt(curve, s);
    const Eigen::Matrix3d R = pt.orientation.toRotationMatrix();  // x = tangent, y = d1, z = d2
    CosseratState st;
    st.r = pt.position;
    st.D.col(0) = R.col(1);
    st.D.col(1) = R.col(2);
    st.D.col(2) = R.col(0);
    st.n = Vec3(0.0, 0.0, curve.force);
    st.m = pt.moment;
    return st;
  };
}

StabilityVerdict ellipticStability(const Rod& rod, const EllipticCurve& curve, const StabilityOptions& opt) {
  const StateEvaluator state = ellipticEvaluator(curve);
  return bothClampedStability(rod, state(0.0), opt, state);
}

}  // namespace helix_rod::core
