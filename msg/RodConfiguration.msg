# One equilibrium configuration of the rod, all vectors in header.frame_id (the base frame).
# Quantities that do not apply to a status are 0, never NaN.
Header header

uint8 OK=0              # a helix with positive radius
uint8 STRAIGHT=1        # torque parallel to force: straight twisted rod
uint8 NO_EQUILIBRIUM=2  # the load admits no equilibrium of the requested kind
uint8 INVALID_INPUT=3   # NaN/Inf, zero load, invalid rod or frame: see message
uint8 PURE_COUPLE=4     # zero force: pure couple, straight rod along the torque
uint8 GENERAL=5         # configuration from the constants (a, l, m, p), elliptic solution (CONSTANTS requests)
uint8 status
string message

float64 radius          # R [m]
float64 theta           # angle between tangent and helix axis [rad], in [0, pi]
float64 helix_angle     # pi/2 - theta [rad]
float64 pitch           # signed pitch along the axis, 2 pi R cot(theta) [m]
float64 turns           # L sin(theta) / (2 pi R)
float64 curvature       # kappa [1/m]
float64 torsion         # tau [1/m]
float64 twist_rate      # u3 = M3 / C [rad/m]
float64 axial_force     # F signed along axis_direction [N]
float64 axial_moment    # M_par = m . k [N m]
float64 twist_moment    # M3 = m . t [N m]
int8 chi                # rotation sense about the axis, +-1 (0: straight)
int8 handedness         # +1 right, -1 left, 0 undefined
bool tension            # F cos(theta) > 0 (GENERAL: n . t > 0 all along the rod)

# The paper's integral constants (zeta axis = axis_direction): p = 2F/A, l = M_par/A, m = M3/A,
# a = |m_perp|^2/A^2 + p cos(theta); roots of f(g) = (a - p g)(1 - g^2) - (m - l g)^2, ascending.
float64 a
float64 l
float64 m
float64 p
float64[] roots

geometry_msgs/Point axis_point        # a point of the helix axis [m]
geometry_msgs/Vector3 axis_direction  # unit axis k
geometry_msgs/Pose tip_pose           # x axis = tangent, y = principal normal, z = binormal
geometry_msgs/Pose base_pose          # base at the origin of the base frame

float64 residual        # max relative error of the equilibrium equations (1), (2), (4)
float64 solve_time      # [s]
uint32 branch_index     # index of this branch in the ascending-beta list
uint32 branch_count
string method           # "direct" (closed form) or the method used

# Additions beyond the contract.
float64 beta            # signed tip angle (chi * theta) [rad]
float64 energy          # elastic energy [J]
bool fold               # the branch is (nearly) a double root: a fold of the branch set
float64 fold_measure    # |h'(beta)| normalised; near 0 at a fold
bool branch_lost        # the branch followed so far disappeared (fold); another one was picked
float64 length          # L [m]
float64 diameter        # d [m]
float64 bending_strain  # kappa d / 2; beyond ~0.01-0.05 the linear-elastic Kirchhoff model leaves its range
uint32 iterations       # iterations of the method (0 for the closed form)
bool self_contact       # parts of the rod more than a half turn apart come closer than its diameter
float64 contact_distance  # smallest such centre-line distance [m]; 0 when the rod has no two such parts
# GENERAL only (0 otherwise): the elliptic solution's modulus and period, the range of the distance to the axis.
float64 k2              # k^2 = (g2 - g1)/(g3 - g1)
float64 period          # arc length of one oscillation of theta [m] (0 when infinite, k = 1)
float64 rho_min         # [m]
float64 rho_max         # [m]

# Held rods (clamped modes, physics.md §10). Poses of these modes are the material frame: x = d3 (tangent),
# y = d1, z = d2; the base is clamped at the origin of the base frame with d3 = +x, d1 = +y, d2 = +z.
uint8 BOUNDARY_FREE=0          # today's helix modes: the solution places the base (base_pose is part of it)
uint8 BOUNDARY_CLAMPED=1       # base clamped, dead load on the free tip (cantilever)
uint8 BOUNDARY_BOTH_CLAMPED=2  # base and tip clamped (tip pose held)
uint8 boundary
geometry_msgs/Wrench base_wrench  # n(0) and m(0) (moment about the base point), base-frame components [N, N m]

# Stability of this equilibrium (docs/stability_of_equilibria.md).
uint8 STABILITY_UNKNOWN=0
uint8 STABLE=1
uint8 UNSTABLE=2
uint8 stability
float64 conjugate_point    # s*/L of the first conjugate point in (0, 1], 0 when there is none
float64 stability_margin   # dimensionless, > 0 stable, < 0 unstable (definition in README)
string stability_note      # why the verdict is UNKNOWN, or which test gave it
bool snapped               # the followed equilibrium lost stability; this is the stable one it snapped to

float64 pipeline_time      # [s] from the start of the input's callback to the publication of this message

# Gravity, which the closed form leaves out (docs/manipulation.md §5); both 0 when ~density is 0 (not given).
float64 gravity_number     # w L^3 / A: the rod's weight per length w = rho g pi d^2/4 against its stiffness
float64 gravity_sag        # estimated sag relative to L: gamma/384 held at both ends, gamma/8 otherwise (one end)
