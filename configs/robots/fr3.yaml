# The Franka Research 3 as the controller sees it. Kinematics and inertias come from the URDF that
# franky-sim ships (Franka Robotics' franka_description; read by both Pinocchio and MuJoCo); this
# file holds the limits, gains and collision capsules. Units: SI (m, rad, s, N, Nm).
description: fr3              # the URDF and collision meshes in franky-sim's package assets
joint_names: [fr3_joint1, fr3_joint2, fr3_joint3, fr3_joint4, fr3_joint5, fr3_joint6, fr3_joint7]
finger_joints: [fr3_finger_joint1, fr3_finger_joint2]
finger_opening: 0.04          # m, fingers locked open
tcp_frame: fr3_hand_tcp       # URDF frame 0.1034 m beyond the hand flange

# From the URDF (tests/controller/test_robot_model.py checks they still agree).
position_min: [-2.9007, -1.8361, -2.9007, -3.077, -2.8763, 0.4398, -3.0508]
position_max: [2.9007, 1.8361, 2.9007, -0.1169, 2.8763, 4.6216, 3.0508]
# the datasheet's top speeds; the FR3 lowers them near its position limits (libfranka's
# position-based velocity limits), which the QP's velocity barrier does not model
velocity_limit: [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26]      # rad/s
torque_limit: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]         # Nm
torque_rate_limit: 1000.0                                         # Nm/s (1 Nm per 1 ms step)
# kg m^2: the motors' reflected inertia, which the URDF leaves out; the value franky-sim's MJCF
# gives every joint. Without it the controller's model puts a tenth of the wrist's inertia in M,
# and the QP's barrier asks for accelerations the arm does not make (on franky-sim a crossing
# sphere came to 21 mm of the hand against a 30 mm margin; 34 mm with it). On a real FR3,
# identify it.
armature: [0.195, 0.195, 0.195, 0.195, 0.195, 0.195, 0.195]
control_period: 0.001                                             # s

impedance:
  stiffness_translation: 1500.0   # N/m
  stiffness_rotation: 80.0        # Nm/rad
  damping_ratio: 1.0              # D = 2 * ratio * sqrt(K * Lambda_ii), Lambda: task-space inertia
  nullspace_stiffness: 10.0       # Nm/rad towards `posture`
  nullspace_damping_ratio: 1.0
  posture: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]

timing:                            # limits of the commanded TCP motion (Ruckig)
  max_linear_velocity: 0.25        # m/s
  max_angular_velocity: 1.0        # rad/s
  max_linear_acceleration: 1.0     # m/s^2
  max_angular_acceleration: 4.0    # rad/s^2
  max_jerk: 10.0                   # on the scaled arc length, m/s^3
  lag_slow: 0.02                   # m: the command slows while the TCP lags it by more
  lag_stop: 0.05                   # m: and waits for it from this lag on

qp:
  task_weight: 100.0               # QP metric M + w J^T Lambda J: prefer null-space corrections
  eps_abs: 1.0e-8
  eps_primal_infeasible: 1.0e-9    # ProxSuite's default (1e-4) calls some tight feasible QPs infeasible
  max_iter: 20                     # outer iterations; with max_iter_inner this bounds the time
  max_iter_inner: 20
  influence_distance: 0.15         # m: link-obstacle pairs beyond this do not enter the QP
  max_distance_rows: 16             # link-obstacle rows in the QP at most
  max_pairs_per_obstacle: null     # closest capsules of each obstacle in the QP (null: all)
  barrier_k1: 40.0                 # d'' + k1 d' + k2 (d - d_safe) >= 0
  barrier_k2: 400.0
  barrier_buffer: 0.003            # m: the barrier holds margin + buffer
  table_height: 0.0                # m: world z of the table top the base stands on (null: none)
  table_margin: 0.01               # m: the links keep this far above it (the same barrier)
  table_brake_deceleration: 2.0    # m/s^2: a link nears the table no faster than it can stop
  table_brake_delay: 0.05          # s: above the margin at this, after this delay (torque ramp)
  joint_limit_margin: 0.05         # rad kept from the URDF limits
  joint_limit_k1: 40.0
  joint_limit_k2: 400.0
  velocity_margin: 0.9             # fraction of the velocity limit the QP allows
  velocity_gain: 50.0              # 1/s
  brake_damping: 20.0              # 1/s, braking fallback

# One capsule per link in the link's frame, fitted to franky-sim's FR3 collision meshes by
# `geoskill capsules --robot fr3` (tests/sim/test_capsule_fit.py checks they contain every
# vertex).
capsules:
  - {link: fr3_link0, a: [-0.0008, 0.0, 0.0517], b: [-0.0568, -0.0009, 0.0208], radius: 0.106}
  - {link: fr3_link1, a: [-0.0002, -0.0532, -0.0002], b: [0.0008, -0.0001, -0.1398], radius: 0.0769}
  - {link: fr3_link2, a: [0.0, 0.0017, 0.0537], b: [0.0008, -0.143, 0.0012], radius: 0.0765}
  - {link: fr3_link3, a: [0.083, 0.042, -0.0019], b: [0.0, 0.0004, -0.0817], radius: 0.0699}
  - {link: fr3_link4, a: [0.0007, -0.0006, 0.0426], b: [-0.0823, 0.0838, 0.0], radius: 0.0695}
  - {link: fr3_link5, a: [-0.0001, 0.0663, 0.0023], b: [0.0025, 0.0121, -0.2442], radius: 0.068}
  - {link: fr3_link6, a: [0.087, 0.0085, -0.0025], b: [0.0222, 0.0074, 0.0041], radius: 0.0754}
  - {link: fr3_link7, a: [-0.0056, -0.0057, 0.0715], b: [0.0326, 0.0326, 0.0838], radius: 0.0494}
  - {link: fr3_hand, a: [-0.0001, -0.0763, 0.0211], b: [-0.0001, 0.0601, 0.0315], radius: 0.0494}
  - {link: fr3_hand, name: fingers, a: [0.0, -0.0564, 0.0849], b: [0.0, 0.0564, 0.0849], radius: 0.0295}
