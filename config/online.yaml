# Online planner (rms_planner.online): classical washout filter with tilt coordination,
# followed by one constrained least squares (QP) per 12 ms step. This is the planner the
# offline optimiser is compared against (thesis §3.1.2, §3.2; SPEC §10) and the warm start
# of the offline solver (thesis §5.3). Read by rms_planner.online.load_online_config; a
# missing key keeps its default, an unknown key is an error.
#
# Frames: head frame REP 103 (x forward, y left, z up); specific force in the IMU
# convention (+9.81 m/s^2 along z at rest upright). Units: SI (m, s, rad).

washout:
  # Translational channel: u = translational_gain * (f_ref - [0, 0, 9.81]) through
  # s/(s + w_b) * s^2/(s^2 + 2 zeta w_n s + w_n^2) (third-order high-pass). The filter
  # also gives the head displacement, which returns to zero (the head is washed back to
  # the start position). Gains are dimensionless, >= 0; frequencies rad/s, > 0.
  # w_b, w_n and zeta are per head axis [x, y, z] (or one number for all): the rail runs
  # along the occupant's y axis and gives the lateral channel the most room, so y is
  # washed out slowest. Tuned on the three shipped manoeuvres (cost with alpha = beta =
  # 0.3, gamma = 0.8): one parameter set for all, as the classical washout has to be.
  translational_gain: 1.0
  translational_break_rad_s: [0.3, 0.3, 0.3]      # w_b
  translational_natural_rad_s: [1.0, 0.3, 0.8]    # w_n
  translational_damping: [1.0, 1.0, 1.0]          # zeta
  # Tilt coordination: tilt_gain * low-pass(f_ref_xy), critically damped second order
  # with natural frequency tilt_lowpass_rad_s, is rendered by tilting the cabin
  # (roll = asin(f_y / g), pitch = -asin(f_x / g)), at most max_tilt_rad (< pi/2) per
  # axis. The tilt follows its target with the time constant tilt_time_constant_s (s),
  # at a rate of at most tilt_rate_max_rad_s per axis, which must stay below the rotation
  # perception threshold 0.05236 rad/s (3 deg/s; validated); the rate changes by at most
  # tilt_acceleration_max_rad_s2 (rad/s^2), so the cabin never jumps in angular velocity.
  tilt_gain: 0.5
  tilt_lowpass_rad_s: 2.0
  tilt_rate_max_rad_s: 0.04           # 2.3 deg/s
  tilt_acceleration_max_rad_s2: 0.2
  tilt_time_constant_s: 0.2
  max_tilt_rad: 0.26                  # 15 deg
  # Rotational channel: rotational_gain * w_ref through the second-order high-pass
  # s^2/(s^2 + 2 zeta_r w_r s + w_r^2); its integral (the orientation offset) returns to 0.
  rotational_gain: 0.5
  rotational_natural_rad_s: 0.3       # w_r
  rotational_damping: 1.0             # zeta_r

tracking:
  # Per-step least squares in the joint accelerations (all values finite, >= 0):
  #   weight_linear_acceleration * |head acceleration - a_cmd|^2            [1/(m/s^2)^2]
  # + weight_angular_acceleration * |head angular acceleration - alpha_cmd|^2 [1/(rad/s^2)^2]
  # + weight_posture * |(qdd - qdd_posture) / qdd_max|^2   (pull to the start pose)
  # + weight_regularisation * |qdd / qdd_max|^2
  weight_linear_acceleration: 1.0
  weight_angular_acceleration: 2.0
  weight_posture: 0.2
  weight_regularisation: 1.0e-4
  # a_cmd = a_washout + position_gain (p_washout - p) + velocity_gain (v_washout - v)
  position_gain_1_s2: 4.0
  velocity_gain_1_s: 4.0
  # alpha_cmd = d/dt w_washout + (w_washout + orientation_gain * log(R' R_washout) - w) / tau
  orientation_gain_1_s: 2.0
  angular_time_constant_s: 0.05       # tau, > 0
  # qdd_posture = -posture_stiffness (q - q0) - posture_damping qd
  posture_stiffness_1_s2: 0.5
  posture_damping_1_s: 1.5

limits:
  # The per-step bounds keep every joint able to stop before its position limit minus
  # position_margin_fraction * range, braking with braking_fraction * qdd_max (in (0, 1);
  # the rest is discrete-time slack), and below (1 - velocity_margin_fraction) * qd_max.
  braking_fraction: 0.8
  position_margin_fraction: 0.01
  velocity_margin_fraction: 0.002

# casadi conic plugin of the per-step QP: qrqp (default, active set) or osqp.
qp_solver: qrqp

start_pose_search:
  # Start pose of largest acceleration capability (rms_planner.online.start_pose):
  # mean over n_directions unit directions of the largest pure-translation head
  # acceleration, with every joint margin_fraction of its range from its limits; coarse
  # grid (grid_points per axis over A2, A3) + SLSQP refinement of the best candidates.
  n_directions: 60
  margin_fraction: 0.25
  grid_points: 9
  refine_candidates: 3

# >>> start_pose (written by: python -m rms_planner.online.start_pose --write)
start_pose:
  # Fixed start pose of the online planner, rad (rail m), by joint name.
  q0:
    joint_a1: 0.083944
    joint_a2: -1.302845
    joint_a3: 0.785500
    joint_a4: -0.168515
    joint_a5: 0.523500
    joint_a6: 0.146291
    joint_e1: -5.500000
  # Capability measure of q0 (mean max pure-translation head acceleration), m/s^2.
  capability_m_s2: 1.6381
  command: python -m rms_planner.online.start_pose --write
# <<< start_pose
