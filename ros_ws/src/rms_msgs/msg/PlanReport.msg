# The outcome of one offline planning run, with the independent check of the result.

std_msgs/Header header   # stamp: when the plan finished; frame_id: the head frame

bool success             # true iff the solver converged and the independent check found no violation
string status            # solver return status, human-readable (e.g. "Solve_Succeeded")
uint32 iterations        # solver iterations
float64 solve_time_s     # wall-clock time inside the solver, s
float64 setup_time_s     # wall-clock time to build the optimisation problem, s

# Cost (thesis eq. 3.18), dimensionless (s * weighted squared error), and its terms.
float64 cost             # total = sum of the terms below
float64 cost_a_abs       # integral of a_abs^2 (specific force magnitude error)
float64 cost_a_dir       # integral of a_dir^2 (specific force direction error)
float64 cost_w_abs       # integral of w_abs^2 over T_higher (angular velocity magnitude error)
float64 cost_w_dir       # integral of w_dir^2 (angular velocity direction error)
float64 cost_tuning      # (1/alpha - 1) + (1/beta - 1) when tuned, else 0
float64 standstill_cost  # the cost of not moving at the start configuration, same weights

float64 alpha            # alpha used (tuned value when tune_alpha_beta)
float64 beta             # beta used (tuned value when tune_alpha_beta)
string[] joint_names     # joint order of every per-joint array below
float64[] start_configuration   # q0 used (optimised when optimise_start), rad / m

# Peak use of each limit per joint, fraction of the limit (1.0 = at the limit), over the
# whole trajectory at the 12 ms samples and between them. Position use is measured
# towards the nearer bound: 1.0 at either bound, 0 at the middle of the range.
float64[] peak_position_use
float64[] peak_velocity_use
float64[] peak_acceleration_use

uint32 violations        # limit violations found by the independent check (tolerance 1e-6 relative)

# RMS error (reference - perceived) per head-frame axis x, y, z over the whole horizon.
float64[3] rms_specific_force     # m/s^2
float64[3] rms_angular_velocity   # rad/s (against the high-pass filtered reference)
