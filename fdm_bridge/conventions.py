"""The elevator sign convention, decided once for the whole project.

Every plant interface, log column, trim output and plot uses the **standard
convention**: ``elevator_rad > 0`` is trailing edge down, which pitches the nose
DOWN (Cm_de < 0).  JSBSim and Beard & McLain use it too.

The paper's model (8) writes ``q_dot = f_i4 + delta_ie``: a *nose-up* signal
with unit gain.  The controller therefore computes a nose-up pitch-acceleration
command and converts it to a physical deflection with the airframe's nominal
effectiveness ``b = qbar S c Cm_de / Iyy`` (negative, [1/s^2]):
``elevator_rad = pitch_accel_cmd / b``.  A nose-up command gives a negative
``elevator_rad``; ``tests/unit/fdm_bridge/test_conventions.py`` and the JSBSim
integration tests check that it raises q on both plants.  The saturation limit
|elevator| < 0.8 rad applies to this physical deflection.
"""

from __future__ import annotations

import math

#: Sign of ``elevator_rad`` that pitches the nose up.
NOSE_UP_ELEVATOR_SIGN = -1.0


# The lateral-directional axes: JSBSim's NED / body-axes signs against the testbed's frame
# (docs/three-d.md, "Frames and signs": x forward, y left, z up, course counter-clockwise seen from
# above, bank > 0 right wing down).

#: Sign of JSBSim's ``attitude/phi-rad`` in the testbed's bank: both are right wing down (phi_NED = phi).
BANK_SIGN = 1.0


def course_from_ned(psi_ned_rad: float, psi0_rad: float = 0.0) -> float:
    """The testbed's course or heading chi [rad], counter-clockwise from +x and wrapped to (-pi, pi], from
    JSBSim's clockwise-from-north angle (heading or ground track), with the x axis at true heading psi0:
    chi = psi0 - psi_NED (docs/three-d.md, "To NED")."""
    chi = math.remainder(psi0_rad - psi_ned_rad, 2.0 * math.pi)
    return math.pi if chi == -math.pi else chi


def y_from_east(east_m: float, north_m: float = 0.0, psi0_rad: float = 0.0) -> float:
    """The testbed's y [m] (to the left of x) from a north and east offset, with the x axis at true heading
    psi0: y = N sin(psi0) - E cos(psi0), the inverse of docs/three-d.md's map (y = -E at psi0 = 0)."""
    return north_m * math.sin(psi0_rad) - east_m * math.cos(psi0_rad)
