# Side grasp with a 90 degree turn of the hand about the approach axis (paper Sec. V-A).
# `scene` and `demos` are read by sim.demo_config (the demonstrations are recorded in MuJoCo by
# `geoskill demos --skill grasp`); `model` and `training` are read by model.skill_config.
# Units SI; yaw angles about the world z axis, in degrees.
name: grasp
description: >-
  Reach one can on the table from start poses spread over 30+ cm and grasp it from the side:
  horizontal approach, the gripper closing horizontally, the hand turning 90 degrees about the
  approach axis on the way.
position_dim: 3
orientation_dim: 4

scene:
  objects:
    - {name: can, kind: can, position: [0.50, 0.05], radius: 0.033, height: 0.16}

demos:
  type: grasp
  target: can
  count: 8                    # demos
  seed_offset: 0
  max_attempts: 3             # redraws of a demo that is not clean
  timing:                     # the controller's TCP limits (Ruckig re-times each path)
    speed: 0.18               # m/s max TCP speed, per demo x [1 - jitter, 1 + jitter]
    acceleration: 0.5         # m/s^2
    jerk: 4.0
    jitter: 0.15
  duration_jitter: 0.15       # every scripted duration x [0.85, 1.15]
  settle_time: 0.3            # s at the start pose before recording
  ik_seed: [-0.4, 0.3, 0.0, -2.2, 1.2, 1.6, -0.3]
  start:
    centres:                  # demo k starts near centres[k % 8]: spread over ~40 cm
      - [0.30, -0.25, 0.30]
      - [0.45, -0.30, 0.42]
      - [0.58, -0.20, 0.30]
      - [0.38, -0.10, 0.45]
      - [0.52, -0.08, 0.40]
      - [0.30, -0.35, 0.40]
      - [0.55, -0.30, 0.35]
      - [0.45, -0.18, 0.25]
    position_jitter: 0.02
    yaw_deg: 90               # approach axis (hand z) at the start: along +y like the grasp
    twist_deg: -90            # the hand starts turned -90 degrees about it
    orientation_jitter_deg: 5
  reach:
    duration: 2.5
    via:
      - {at: 0.5, offset: [0.0, 0.0, 0.04], jitter: 0.02}
    rotate: [0.1, 0.85]       # the hand turns during this part of the reach
  grasp:
    height: 0.10              # TCP above the table, on the can's axis
    yaw_from_bearing_deg: 90  # approach axis = bearing of the can + 90: the hand moves sideways
    standoff: 0.12            # straight horizontal approach over the last 12 cm
    approach_duration: 1.0
    entry_speed: 1.0
    position_jitter: 0.002
    yaw_jitter_deg: 3
    pitch_jitter_deg: 2
    roll_jitter_deg: 3
    dwell: 0.3

model:                        # the VAE (model.skill_config.ModelConfig, model/vae.py)
  latent_dim: 2
  hidden: [200, 100]          # encoder widths; the decoder mirrors them
  rbf_centres: 500            # k-means centres of the uncertainty RBF networks
  rbf_bandwidth_scale: 0.1    # narrow bandwidth h = scale * spread of the centres / 4
  rbf_wide_scale: 0.6         # wide bandwidth H, the same way: sigma keeps growing far out
  rbf_wide_weight: 1.0e-5     # the wide kernel's weight f (small: valleys stay narrow)
  eps_precision: 1.0e-12      # floor of the position precision (normalised units)
  eps_kappa: 1.0e-2           # floor of the vMF concentration
  cluster_offset: 1.0         # the q and -q clusters keep |z1| > this

training:                     # the two phases (model.skill_config.TrainingConfig, model/training.py)
  epochs: 300
  rbf_epochs: 200
  batch_size: 256
  learning_rate: 1.0e-3
  rbf_learning_rate: 1.0e-2
  rbf_samples: 2              # phase 2: draws z ~ q(z|x,q) per training row
  phase1_sigma: 0.02          # phase 1: fixed position std (normalised units)
  phase1_kappa: 1.0e4         # phase 1: fixed vMF concentration
  alpha: 1.0                  # weight of log p(x|z) in the ELBO
  beta: 1.0                   # weight of log p(q|z)
  seed: 0
