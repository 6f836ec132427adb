/**
 * @file discrete_rod.h
 * @brief A discretised Kirchhoff rod: N straight inextensible segments with bending and twist at the joints,
 * its static equilibrium under a dead end wrench found by Newton (ROS-free, Eigen only).
 *
 * Model (discrete elastic rod in the manner of Bergou et al. 2008, isotropic case, quasistatic twist):
 * - Segment j (j = 0 .. N-1) has length h = L/N and unit tangent t_j; the nodes are
 *   x_0 = base position, x_{j+1} = x_j + h t_j, so inextensibility is exact and the unknowns are the N tangents
 *   (2 degrees of freedom each, Newton on the product of spheres with the exponential-map retraction).
 * - Joint i between t_{i-1} and t_i (i = 1 .. N-1, Voronoi length h) and the clamp joint 0 between the base
 *   tangent t_b = t_{-1} and t_0 (length h/2) carry the bending energy of the curvature binormal
 *   kb = 2 a x b / (1 + a.b):  E_i = A |kb|^2 / (2 l_i) = (2 A / l_i) (1 - a.b) / (1 + a.b).
 * - Twist: for an isotropic rod the twisting moment m . t is uniform, so the material angle relative to the
 *   Bishop (parallel-transported) frame is eliminated exactly: C Theta / L = M3 = M_vec . t_{N-1}. Its effect on
 *   the centerline is the holonomy term: under a variation the Bishop frame at the tip turns about t_{N-1} by
 *   dpsi = -sum_i (a_i x b_i).(da_i + db_i) / (1 + a_i.b_i), and the twisting moment does the work M3 dpsi.
 * - Load: force F_vec and moment M_vec (about the tip) applied on the last segment, fixed in space (dead load).
 *   The force is a potential term -F_vec . x_N; a dead couple on a rotating frame is not conservative (its work
 *   is path dependent on SO(3)), so Newton solves the stationarity / virtual-work equations
 *   r_j = P_j (dE/dt_j - h F_vec - [j = N-1] M_vec x t_{N-1} + M3 (k_j + k_{j+1})) = 0,  k_i = (a_i x b_i)/(1 + a_i.b_i),
 *   with the exact (non-symmetric) Jacobian: block tridiagonal plus a rank-one term (from M3's dependence on
 *   t_{N-1}), solved by a banded LU with partial pivoting and Sherman-Morrison, O(N) per iteration.
 *   Globalisation: step capped to a maximum rotation per tangent and an Armijo backtracking line search on
 *   (1/2) |r|^2.
 *
 * Consistency: the centerline converges to the Kirchhoff rod's as O(1/N^2) (see test_discrete_rod.cpp).
 * The clamp sets the base position, tangent d3 and material frame (d1, d2); only the tip frame depends on d1, d2.
 */
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "helix_rod/equilibria/helix.h"
#include "helix_rod/reference/cosserat.h"

namespace helix_rod::core {

struct DiscreteRodOptions {
  double tolerance = 1e-12;    ///< on the scaled residual max_j |r_j| / (h (|F| + |M|/L + A/L^2))
  int max_iterations = 60;     ///< Newton iterations
  double max_rotation = 0.5;   ///< cap on the rotation of any tangent per Newton step [rad]
  bool line_search = true;     ///< Armijo backtracking on (1/2)|r|^2
  double load_factor = 1.0;    ///< fraction of the load applied (used by continuation)
};

/**
 * @brief The second variation of a discretised equilibrium: the independent check of stability/stability.h.
 *
 * Coordinates: the rotation xi_j in R^2 of each segment's tangent (exponential map of the sphere, normal coordinates
 * at the equilibrium, where the coordinate Hessian is the Riemannian one), plus the tip twist for a cantilever.
 * The Hessian is built by central differences of the analytic energy gradient (step 1e-6 rad), the tip-moment
 * potential by second differences in long double; constraints (a held tip) by projection onto their null space.
 */
struct DiscreteHessian {
  bool ok = false;
  std::string message;          ///< empty on success, else why not
  int dimension = 0;            ///< dimension of the variation space (after the constraints)
  int negative = 0;             ///< number of negative eigenvalues (the Morse index)
  /// Smallest eigenvalue divided by h A / L^2 (h = L/N): N-independent as N grows (the continuum second
  /// variation's smallest eigenvalue relative to the integral of |dphi|^2, in units A/L^2). > 0: positive definite.
  double min_eigenvalue = 0.0;
  double asymmetry = 0.0;       ///< max |H - H^T| / max |H| of the finite-difference Hessian before symmetrising
  Eigen::VectorXd eigenvalues;  ///< every eigenvalue, ascending, scaled as min_eigenvalue
};

struct DiscreteRodResult {
  bool converged = false;
  std::string message;          ///< empty on success, else why not
  int iterations = 0;           ///< Newton iterations (factorisations) done
  double residual = 0.0;        ///< final scaled residual (see DiscreteRodOptions::tolerance)
  bool rounding_floor = false;  ///< stopped because the residual reached the rounding floor above tolerance
};

/**
 * @brief The discretised rod: stiffness, length, number of segments, clamp, dead tip load and the current
 * configuration (the tangents). Storage is reused between solves, so repeated solves do not allocate.
 */
class DiscreteRod {
 public:
  /// @p segments >= 1 equal segments of a rod of length @p length and stiffness @p k.
  DiscreteRod(const Stiffness& k, double length, std::size_t segments);

  /// Clamp at s = 0: position and material frame (columns d1, d2, d3 = tangent; orthonormal, right-handed).
  void setClamp(const Vec3& base_position, const Eigen::Matrix3d& base_frame);
  /// Dead load on the tip: force F_vec and moment M_vec about the tip point (physics.md §2).
  void setLoad(const Vec3& force, const Vec3& moment);

  /// Configuration: straight along the clamp tangent.
  void setStraight();
  /// Configuration from N tangents (normalised here).
  void setTangents(const std::vector<Vec3>& tangents);
  /// Configuration from N+1 nodes: t_j = (x_{j+1} - x_j)/|x_{j+1} - x_j| (chord directions).
  void setFromNodes(const std::vector<Vec3>& nodes);
  /// Smooth pseudo-random perturbation of the shape (seeded, deterministic): each tangent is rotated by at most
  /// @p angle [rad], the rotation varying along s as a sum of the first three sine modes (independent of N).
  void perturb(double angle, std::uint32_t seed = 1);

  /// Newton from the current configuration; on return the configuration is the last iterate.
  DiscreteRodResult solve(const DiscreteRodOptions& opt = DiscreteRodOptions());
  /**
   * @brief Load continuation from the current configuration: load factors 1/steps, 2/steps, ..., 1, each step
   * solved by Newton from the previous equilibrium; a failed step is retried with half the increment (up to 8
   * times). Iterations in the result are summed over all steps.
   */
  DiscreteRodResult solveByContinuation(int steps, const DiscreteRodOptions& opt = DiscreteRodOptions());

  // --- Evaluation of the current configuration --------------------------------------------------------
  std::size_t segments() const { return N_; }
  double segmentLength() const { return h_; }
  const std::vector<Vec3>& tangents() const { return t_; }
  /// N+1 node positions, base first.
  std::vector<Vec3> nodes() const;
  void nodes(std::vector<Vec3>* out) const;
  /// Tip position x_N.
  Vec3 tipPosition() const;
  /// Twisting moment M3 = M_vec . t_{N-1} (uniform along the rod) and total twist Theta = L M3 / C [rad].
  double twistMoment() const;
  double twistAngle() const;
  /// Material frame of the last segment (columns d1, d2, d3 = t_{N-1}): the Bishop frame transported from the
  /// clamp, turned about t_{N-1} by twistAngle().
  Eigen::Matrix3d tipFrame() const;
  /// Elastic energy: bending sum_i E_i plus twist C Theta^2 / (2 L) [J].
  double elasticEnergy() const;
  /// Scaled residual max_j |r_j| / (h (|F| + |M|/L + A/L^2)) at load factor @p load_factor.
  double residualNorm(double load_factor = 1.0);

  /**
   * @brief Cantilever stability check at the current configuration, which must be an equilibrium of the load
   * (solve() first): the Hessian of E = bending + C Theta^2 / (2L) - F . x_N + V over the N tangents and the tip
   * twist Theta (its equilibrium value L M3 / C), V = -M . theta(R_tip R_eq^T) the semi-tangential tip moment
   * (theta: rotation vector of the tip frame relative to its equilibrium attitude; stability.h TipMomentModel).
   * Without a tip moment V = 0 and the load is the dead force alone. 2N + 1 coordinates.
   */
  DiscreteHessian cantileverHessian() const;

  // --- For tests and diagnostics ----------------------------------------------------------------------
  /// The residual r (2N components; block j in the basis returned by tangentBasis(j)).
  Eigen::VectorXd residualVector(double load_factor = 1.0);
  /// The exact Jacobian dr/dxi (2N x 2N, dense; for small N).
  Eigen::MatrixXd denseJacobian(double load_factor = 1.0);
  /// The Newton step solving J xi = -r with the banded LU + Sherman-Morrison used by solve().
  Eigen::VectorXd newtonStep(double load_factor = 1.0);
  /// Moves the configuration along xi (2N components) with the exponential map of each sphere.
  void retract(const Eigen::VectorXd& xi);
  /// Orthonormal basis (u, v) of the tangent plane of t_j used for block j.
  Eigen::Matrix<double, 3, 2> tangentBasis(std::size_t j) const { return B_[j]; }

 private:
  void updateBases();
  void computeForces(double lambda);          // fills g_, k_, r_ (and M3_)
  void assemble(double lambda);               // fills band_ and u_, v_ (needs computeForces first)
  bool factorAndSolve(Eigen::VectorXd* xi);   // solves J xi = -r
  double residualScale() const;
  double jointWeight(std::size_t i) const { return i == 0 ? 4.0 * A_ / h_ : 2.0 * A_ / h_; }

  double A_, C_, L_, h_;
  std::size_t N_;
  Vec3 base_pos_ = Vec3::Zero();
  Eigen::Matrix3d base_frame_ = Eigen::Matrix3d::Identity();
  Vec3 F_ = Vec3::Zero(), M_ = Vec3::Zero();

  std::vector<Vec3> t_;                          // tangents
  std::vector<Eigen::Matrix<double, 3, 2>> B_;   // tangent-plane bases
  // Work storage.
  std::vector<Vec3> g_;       // 3D generalised forces conjugate to dt_j
  std::vector<Vec3> k_;       // k_i = (a x b)/(1 + a.b) per joint
  double M3_ = 0.0;
  Eigen::VectorXd r_, u_, v_, y_, z_, xi_;
  std::vector<double> band_;  // banded LU storage
  std::vector<int> ipiv_;
  std::vector<Vec3> t_save_;
};

/**
 * @brief A discretised rod held at both ends (CLAMPED_POSE): base clamp as DiscreteRod (joint 0 of length h/2 to the
 * base tangent), the tip position held by the constraint h sum_j t_j = x_tip - x_base (3 equations; the multiplier
 * is the internal force n), the tip tangent held by a joint of length h/2 to it, the tip material frame held through
 * the twist: Theta(t) = the angle from the Bishop-transported base d1 to the held tip d1 about the tip tangent (on
 * the 2 pi branch nearest the reference), energy C Theta^2 / (2L). The equilibrium is found by Newton on the KKT
 * system (Lagrangian gradient and constraint), with the Lagrangian Hessian by central differences of the analytic
 * gradient (dense, O(N^3) per iteration: a reference for tests, not a fast solver).
 *
 * A straight rod with the tip at distance L leaves the axial multiplier undetermined (the constraint Jacobian has
 * rank 2): there the force set by setForce() is kept and only the transverse constraints are imposed, which is the
 * reduced problem of stability.h.
 */
class HeldDiscreteRod {
 public:
  HeldDiscreteRod(const Stiffness& k, double length, std::size_t segments);

  /// Clamps: position and material frame (columns d1, d2, d3 = tangent) at the base and at the tip.
  void setBase(const Vec3& position, const Eigen::Matrix3d& frame);
  void setTip(const Vec3& position, const Eigen::Matrix3d& frame);
  /// Configuration from N+1 nodes (chord tangents) or N tangents (normalised).
  void setFromNodes(const std::vector<Vec3>& nodes);
  void setTangents(const std::vector<Vec3>& tangents);
  /// Multiplier (internal force n) guess, kept as is when it is undetermined (straight rod).
  void setForce(const Vec3& n) { lambda_ = n; }
  /// The twist branch: Theta is taken on the 2 pi branch nearest to @p theta [rad] (e.g. the continuum's u3 L).
  void setTwistReference(double theta) { theta_ref_ = theta; }

  /// Newton on the KKT system from the current configuration (tolerance on the scaled Lagrangian gradient).
  DiscreteRodResult solve(const DiscreteRodOptions& opt = DiscreteRodOptions());
  /// Hessian of the Lagrangian on the null space of the constraint Jacobian (the held-tip variations).
  DiscreteHessian hessian();

  std::size_t segments() const { return N_; }
  const std::vector<Vec3>& tangents() const { return t_; }
  Vec3 force() const { return lambda_; }
  /// Twist Theta(t) [rad] on the reference branch; twisting moment C Theta / L.
  double twistAngle() const;
  Vec3 tipPosition() const;
  /// Bending + twist energy [J].
  double energy() const;
  /// Max |h sum t_j - (x_tip - x_base)| / L.
  double constraintResidual() const;
  /// The Lagrangian's gradient in the tangent-plane bases (2N; for tests) and its scale-free maximum norm.
  Eigen::VectorXd lagrangianGradient() const;
  double gradientNorm() const;
  /// Orthonormal basis (u, v) of the tangent plane of t_j (the coordinates of block j).
  Eigen::Matrix<double, 3, 2> tangentBasis(std::size_t j) const;
  /// Moves the configuration along xi (2N components) with the exponential map of each sphere.
  void retract(const Eigen::VectorXd& xi);

 private:
  void gradientR3(const std::vector<Vec3>& t, std::vector<Vec3>* g) const;  // energy gradient, 3D per tangent
  double twistOf(const std::vector<Vec3>& t) const;
  Eigen::MatrixXd lagrangianHessian();
  Eigen::MatrixXd constraintJacobian() const;

  double A_, C_, L_, h_;
  std::size_t N_;
  Vec3 base_pos_ = Vec3::Zero(), tip_pos_ = Vec3::Zero();
  Eigen::Matrix3d base_frame_ = Eigen::Matrix3d::Identity(), tip_frame_ = Eigen::Matrix3d::Identity();
  Vec3 lambda_ = Vec3::Zero();
  double theta_ref_ = 0.0;
  std::vector<Vec3> t_;
};

/**
 * @brief A held discretised rod set up from a continuum equilibrium sampled at N+1 uniform nodes s_j = j L/N
 * (states[0] at the base, states[N] at the tip): clamps from the end states, chord tangents, force n, twist
 * reference u3 L = (m . d3) L / C.
 */
HeldDiscreteRod heldDiscreteRodFrom(const Stiffness& k, double length, const std::vector<CosseratState>& states);

/**
 * @brief A discretised rod set up like helix branch @p b: clamped at b's base pose (position, tangent, material
 * frame d1 = principal normal, d2 = binormal), loaded with branchWrench(b), and configured as the closed-form
 * centerline sampled at the N+1 nodes s = j L / N (chord tangents).
 */
DiscreteRod discreteRodFor(const Rod& rod, const HelixBranch& b, std::size_t segments);

}  // namespace helix_rod::core
