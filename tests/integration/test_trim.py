"""Trim on both plants: agreement, and the balance each claims."""

import numpy as np
import pytest

from fdm_bridge import properties as P
from fdm_bridge import trim_jsbsim, trim_simplified
from fdm_bridge.errors import TrimError
from fdm_bridge.jsbsim_plant import JSBSimFollower
from fdm_bridge.options import RealismOptions
from fdm_bridge.units import FT_TO_M


@pytest.mark.parametrize("V", [25.0, 30.0, 35.0])
@pytest.mark.parametrize("gamma", [0.0, np.radians(3.0)])
def test_trims_agree(V, gamma):
    """alpha and elevator within 0.002 rad, thrust within 5 % (the tolerance the trims are held to).

    Both trims solve the same equations on the same numbers (test_airframe_identity),
    JSBSim adding only Earth rotation, which the simplified plant's apparent gravity
    absorbs; measured differences are ~1e-9, far inside the tolerance.
    """
    s = trim_simplified(V, gamma, 300.0)
    j = trim_jsbsim(V, gamma, 300.0, realism=RealismOptions())
    print(
        f"V={V} gamma={gamma:.4f}: alpha {s.alpha_rad:.6f}/{j.alpha_rad:.6f}, "
        f"elevator {s.elevator_rad:.6f}/{j.elevator_rad:.6f}, thrust {s.thrust_n:.4f}/{j.thrust_n:.4f}"
    )
    assert abs(s.alpha_rad - j.alpha_rad) < 0.002
    assert abs(s.elevator_rad - j.elevator_rad) < 0.002
    assert abs(s.thrust_n - j.thrust_n) < 0.05 * s.thrust_n


def test_jsbsim_trim_is_an_equilibrium():
    """JSBSim's own body accelerations at the trim vanish (< 1e-8 in SI), printed."""
    t = trim_jsbsim(30.0, 0.0, 300.0)
    f = JSBSimFollower()
    f.set_initial_state(0.0, 300.0, 30.0, 0.0, t.alpha_rad, t.elevator_rad, t.thrust_n)
    s = f.session
    udot, wdot = s.get(P.UDOT_FPS2) * FT_TO_M, s.get(P.WDOT_FPS2) * FT_TO_M
    qdot = s.get(P.QDOT_RAD_S2)
    print(f"JSBSim residuals: u_dot {udot:.2e} m/s^2, w_dot {wdot:.2e} m/s^2, q_dot {qdot:.2e} rad/s^2")
    assert max(abs(udot), abs(wdot), abs(qdot)) < 1e-8


def test_trim_reports_the_limit_hit():
    with pytest.raises(TrimError, match="stall limit hit"):
        trim_jsbsim(12.0, 0.0, 300.0)
    with pytest.raises(TrimError, match="thrust limit hit"):
        trim_simplified(30.0, np.radians(60.0), 300.0)
