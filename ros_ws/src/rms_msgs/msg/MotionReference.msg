# A motion reference: what the occupant of the real vehicle feels, sampled at a fixed
# period. The planner renders it on the simulator.
#
# Frame: header.frame_id names the occupant head frame (default "occupant_head"), REP 103
# axes: x forward, y left, z up, fixed to the occupant's head.
# header.stamp is the time of the first sample (sample i is at stamp + i * sample_period_s).

std_msgs/Header header

# Sample period in seconds. 0.012 s (the KUKA controller rate, 83.33 Hz) is what the
# planner accepts; other periods are rejected with a message (resample first).
float64 sample_period_s

# Specific force at the head, m/s^2, in the head frame, one entry per sample, in time
# order. IMU convention (as sensor_msgs/Imu linear_acceleration): +9.81 m/s^2 along +z for
# an occupant sitting upright at rest. Must have the same length as angular_velocity.
geometry_msgs/Vector3[] specific_force

# Angular velocity of the head frame w.r.t. the inertial frame, rad/s, expressed in the
# head frame, one entry per sample, in time order (as sensor_msgs/Imu angular_velocity).
# Not yet high-pass filtered: the planner applies the 0.4 Hz high-pass itself.
geometry_msgs/Vector3[] angular_velocity
