"""Plant options: rates and the realism the paper's model leaves out."""

from __future__ import annotations

from dataclasses import dataclass, field

from controller.errors import ConfigError
from fdm_bridge.errors import RateError


@dataclass(frozen=True)
class RealismOptions:
    """Switchable effects on top of the paper's model (2)-(7).

    With ``servo``, ``thrust_lag`` and ``stall`` all False the plant is the
    paper's model.  Defaults are typical small-UAV values (paper notes, "The
    airframe").
    """

    servo: bool = True
    """Elevator servo: d(delta)/dt = clip((delta_cmd - delta)/servo_tau_s, +-servo_rate_limit_rad_s)."""
    thrust_lag: bool = True
    """Thrust lag: dT/dt = (T_cmd - T)/thrust_tau_s."""
    stall: bool = True
    """Lift blended to a flat plate past ``stall_alpha0_rad`` (Beard & McLain, sigmoid rate ``stall_rate``)."""
    servo_tau_s: float = 0.05
    servo_rate_limit_rad_s: float = 6.0
    thrust_tau_s: float = 0.1
    stall_rate: float = 50.0
    stall_alpha0_rad: float = 0.4712

    def __post_init__(self) -> None:
        for name in ("servo_tau_s", "servo_rate_limit_rad_s", "thrust_tau_s", "stall_rate", "stall_alpha0_rad"):
            value = getattr(self, name)
            if not (value > 0.0):
                raise ConfigError(f"realism.{name} = {value!r}: must be > 0")

    @classmethod
    def off(cls) -> RealismOptions:
        """The paper's model: no servo, no thrust lag, linear lift."""
        return cls(servo=False, thrust_lag=False, stall=False)

    @property
    def stall_model(self) -> tuple[float, float] | None:
        return (self.stall_rate, self.stall_alpha0_rad) if self.stall else None


@dataclass(frozen=True)
class PlantRates:
    """Control and FDM rates; the FDM rate must be an integer multiple of the control rate."""

    control_rate_hz: float = 100.0
    fdm_rate_hz: float = 200.0
    substeps: int = field(init=False)

    def __post_init__(self) -> None:
        if not (self.control_rate_hz > 0.0):
            raise RateError(f"control_rate_hz = {self.control_rate_hz!r}: must be > 0")
        if not (self.fdm_rate_hz > 0.0):
            raise RateError(f"fdm_rate_hz = {self.fdm_rate_hz!r}: must be > 0")
        ratio = self.fdm_rate_hz / self.control_rate_hz
        k = round(ratio)
        if k < 1 or abs(ratio - k) > 1e-9 * ratio:
            raise RateError(
                f"fdm_rate_hz = {self.fdm_rate_hz!r}: must be an integer multiple of "
                f"control_rate_hz = {self.control_rate_hz!r} (ratio {ratio:.6g})"
            )
        object.__setattr__(self, "substeps", int(k))

    @property
    def control_dt_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def fdm_dt_s(self) -> float:
        return 1.0 / self.fdm_rate_hz
