"""rms_playback: 12 ms playback of planned trajectories, MCAP recording, Rerun export.

Independent of rms_planner on purpose: it re-checks every trajectory against the limits
with its own code before moving anything, as a controller would.
"""
