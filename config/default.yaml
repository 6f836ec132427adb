# helix_rod_node defaults: the paper's Table 1 material and length (identical to the built-in defaults).
youngs_modulus: 3.89e+9  # E [Pa] (YAML 1.1 needs the sign: 3.89e9 would be a string)
poisson_ratio: 0.25      # nu [-]
diameter: 0.005          # d [m] (0.5 cm)
length: 0.040            # L [m] (40 mm)
base_frame: rod_base
tip_frame: rod_tip
axis_frame: rod_axis
samples: 100             # centerline samples
tube_sides: 16           # sides of the tube mesh
tf_timeout: 0.05         # [s] wait for the transform of a wrench's frame
tf_rate: 10.0            # [Hz] periodic re-broadcast of rod_tip and rod_axis
branch_jump: 0.5         # [rad] largest beta change of one continuation sub-step (beyond it: fold, branch lost)
search_budget: 1.0       # clamped search budget, a multiple of the default (1: 99.2 % recall, 0.5: 97.7 % at half the cost), [0.25, 16]
follow_branch: true      # continuation from the previous branch
tube_color: [1.0, 0.45, 0.0, 1.0]
adaptive_sampling: true  # sample count from chord_tolerance, within [min_samples, max_samples]; false: `samples`
chord_tolerance: 0.01    # largest chord deviation from the arc, as a fraction of the diameter
min_samples: 8
max_samples: 5000
max_tube_vertices: 300000  # tube vertex budget (3 per triangle); sides, then rings, are reduced to fit
publish_tube: true
publish_centerline: true
publish_tf: true
publish_labels: true
publish_branches: false
compute_stability: true
prefer_stable: true
change_tolerance: 0.0    # [m] a new load that moves the shape less than this republishes nothing (0: off)
display_rate: 30.0       # [Hz] most ~centerline and ~markers messages a second (0: every load)
lod_pixels: 1000.0       # on-screen size of the whole rod assumed by the tube's level of detail (0: off)
boundary: free           # free: a ~wrench gives a free rod's helices; clamped: a dead load on a cantilever
density: 0.0             # [kg/m^3] for the gravity number and sag estimate of every configuration (0: not given)
grip_frame: ""           # a gripper's tf frame whose pose the held tip follows (empty: off)
follow_rate: 50.0        # [Hz] grip_frame lookups a second
