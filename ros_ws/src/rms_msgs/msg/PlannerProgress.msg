# Progress of a running solve, published once per solver iteration.

std_msgs/Header header      # stamp: when the iteration finished
uint32 iteration            # solver iteration count
float64 objective           # current objective value, dimensionless
float64 infeasibility       # primal infeasibility (max constraint violation)
float64 elapsed_s           # wall-clock time since the solve started, s
