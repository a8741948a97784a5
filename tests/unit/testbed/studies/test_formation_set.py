"""The random formations draw only starts the airframe can fly, and the suite makes a refused formation a row."""

from __future__ import annotations

import dataclasses
import math

import pytest

from fdm_bridge import RealismOptions, TrimError, trim_simplified
from testbed.studies.formation_set import RANDOM_ALTITUDE_M, random_formation, trimmable
from testbed.studies.suite import fly_formation, suite_table


@pytest.mark.parametrize("mixing", ["light", "heavy"])
def test_every_random_start_and_leader_trims(mixing):
    for k in range(40):
        s = random_formation(k, mixing)
        V, vz = s.leader.velocity_mps
        states = [(f.airspeed_mps, f.gamma_rad) for f in s.followers] + [(math.hypot(V, vz), math.atan2(vz, V))]
        for speed, gamma in states:  # the plant's own trim, not the generator's rule, is the reference
            t = trim_simplified(speed, gamma, RANDOM_ALTITUDE_M, realism=RealismOptions())
            assert 0.0 < t.thrust_n < 120.0, (s.name, speed, gamma)


def test_the_start_of_the_report_does_not_trim_and_is_refused_by_the_rule():
    # 19.9 m/s descending at 0.078 rad needs negative thrust (the hostile-input report's example)
    with pytest.raises(TrimError, match="would have to brake"):
        trim_simplified(19.9, -0.078, RANDOM_ALTITUDE_M, realism=RealismOptions())
    assert not trimmable(19.9, -0.078, RANDOM_ALTITUDE_M) and trimmable(30.0, 0.0, RANDOM_ALTITUDE_M)


def test_a_formation_refused_before_flight_is_a_row_of_the_suite():
    s = random_formation(0, "light")
    bad = dataclasses.replace(s.followers[0], airspeed_mps=19.9, gamma_rad=-0.078)
    s = dataclasses.replace(s, followers=(bad, *s.followers[1:]))
    row = fly_formation((s, "simplified"))
    assert row["verdict"].startswith("refused: ") and "cannot be trimmed" in row["verdict"], row
    table = suite_table([row])
    assert "refused: " in table and "0 of 1 flights keep every promise." in table
