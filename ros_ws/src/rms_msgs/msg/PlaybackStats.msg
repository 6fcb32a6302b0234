# Timing statistics of one playback run at the 12 ms rate.

std_msgs/Header header      # stamp: when playback ended
uint32 ticks                # commands published
float64 period_mean_ms      # mean time between consecutive commands, ms
float64 jitter_p99_ms       # 99th percentile of |actual - deadline|, ms
float64 jitter_max_ms       # maximum of |actual - deadline|, ms
uint32 missed_deadlines     # ticks published more than one period after their deadline
bool completed              # true if the trajectory ran to its end, false if stopped or preempted
string reason               # why playback ended ("completed", "stopped", "preempted", ...)
