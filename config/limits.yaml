# Joint acceleration limits, +/- value, thesis Table 2.1 (simulation model).
# rad/s^2 for the robot axes A1..A6, m/s^2 for the rail E1. Keyed by URDF joint name;
# every name in rms_planner.JOINT_NAMES must appear. The position and velocity limits are
# in the URDF (config/kr500_rail.urdf, <limit lower upper velocity>).
qdd_max:
  joint_a1: 1.7
  joint_a2: 1.3
  joint_a3: 2.2
  joint_a4: 0.7
  joint_a5: 1.6
  joint_a6: 1.1
  joint_e1: 0.8
