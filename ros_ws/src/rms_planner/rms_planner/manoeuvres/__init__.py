"""Reference manoeuvres: physical models that generate the bags in ``bags/``.

* :mod:`.vehicle` -- double lane change (ISO 3888-1) of a car: kinematic single-track
  model with body roll (``overtaking_10mps``, ``overtaking_18mps``).
* :mod:`.landing` -- touchdown of a transport aircraft on spring-damper gear
  (``landing_impact``).
* :mod:`.rigid_body` -- from a body motion to the IMU signals at the occupant's head.
* :mod:`.bagwriter` -- writing the bags, reading them back, comparing contents.
* :mod:`.generate` -- the ``make_bags`` command (parameters in ``config/manoeuvres.yaml``).
"""

from __future__ import annotations
