"""Plant options: the rate rule, realism validation, and defaults kept in step with the XML."""

import pytest

from controller.errors import ConfigError
from fdm_bridge.errors import RateError
from fdm_bridge.options import PlantRates, RealismOptions
from tests.xml_reference import declared_properties


@pytest.mark.parametrize("control, fdm, substeps", [(100, 200, 2), (50, 500, 10), (100, 100, 1)])
def test_integer_ratio_accepted(control, fdm, substeps):
    assert PlantRates(control, fdm).substeps == substeps


@pytest.mark.parametrize("control, fdm", [(100, 250), (100, 50), (30, 100), (0, 100), (100, -1)])
def test_non_integer_or_bad_ratio_refused(control, fdm):
    with pytest.raises(RateError, match="rate"):
        PlantRates(control, fdm)


def test_bad_realism_value_named():
    with pytest.raises(ConfigError, match=r"realism\.servo_tau_s = -1"):
        RealismOptions(servo_tau_s=-1.0)


def test_realism_defaults_match_the_xml():
    """The XML's own defaults (used when the XML is flown outside the bridge) equal the options'."""
    props = declared_properties()
    r = RealismOptions()
    assert props["fcs/elevator-servo/tau-s"] == r.servo_tau_s
    assert props["fcs/elevator-servo/rate-limit-rad_s"] == r.servo_rate_limit_rad_s
    assert props["propulsion/thrust-lag/tau-s"] == r.thrust_tau_s
    assert props["aero/stall/M"] == r.stall_rate
    assert props["aero/stall/alpha0-rad"] == r.stall_alpha0_rad
    assert (
        props["fcs/elevator-servo/enabled"],
        props["propulsion/thrust-lag/enabled"],
        props["aero/stall/enabled"],
    ) == (1.0, 1.0, 1.0)


def test_off_is_the_papers_model():
    off = RealismOptions.off()
    assert (off.servo, off.thrust_lag, off.stall) == (False, False, False)
    assert off.stall_model is None
