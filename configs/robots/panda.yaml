# The Franka Panda as the controller sees it. Kinematics and inertias come from the URDF of
# example-robot-data (read by both Pinocchio and MuJoCo); this file holds the limits, gains and
# collision capsules. Units: SI (m, rad, s, N, Nm).
description: panda            # the URDF and collision meshes of example-robot-data
joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
finger_joints: [panda_finger_joint1, panda_finger_joint2]
finger_opening: 0.04          # m, fingers locked open
tcp_frame: panda_hand_tcp     # URDF frame 0.1034 m beyond the hand flange

# From the URDF (tests/controller/test_robot_model.py checks they still agree).
position_min: [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
position_max: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
velocity_limit: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]   # rad/s
torque_limit: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]         # Nm
torque_rate_limit: 1000.0                                         # Nm/s (1 Nm per 1 ms step)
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

# One capsule per link in the link's frame, fitted to example-robot-data's collision meshes by
# `geoskill capsules` (tests/sim/test_capsule_fit.py checks they contain every vertex).
capsules:
  - {link: panda_link0, a: [0.0002, 0.0, 0.0518], b: [-0.0566, -0.0001, 0.0125], radius: 0.1043}
  - {link: panda_link1, a: [0.0, -0.0534, 0.0008], b: [0.0, -0.0002, -0.1397], radius: 0.0763}
  - {link: panda_link2, a: [0.0001, -0.1424, 0.0007], b: [-0.0001, 0.0015, 0.0535], radius: 0.0763}
  - {link: panda_link3, a: [0.083, 0.0425, 0.0004], b: [0.0004, 0.0002, -0.0799], radius: 0.0694}
  - {link: panda_link4, a: [0.0, 0.0, 0.0425], b: [-0.082, 0.0826, 0.0002], radius: 0.0696}
  - {link: panda_link5, a: [0.0, 0.0638, 0.003], b: [0.0002, 0.0104, -0.2438], radius: 0.0675}
  - {link: panda_link6, a: [0.0872, 0.0089, -0.0003], b: [0.0236, 0.0058, 0.0061], radius: 0.0753}
  - {link: panda_link7, a: [-0.005, -0.005, 0.0734], b: [0.0327, 0.0329, 0.0814], radius: 0.0495}
  - {link: panda_hand, a: [-0.0001, -0.0764, 0.0211], b: [-0.0002, 0.0601, 0.0315], radius: 0.0494}
  - {link: panda_hand, name: fingers, a: [0.0, 0.0559, 0.0848], b: [0.0, -0.0559, 0.0848], radius: 0.0296}
