"""The bridge between the testbed and its flight models.

Two plants behind one interface (:class:`~fdm_bridge.plant.Plant`), registered by name
(:mod:`fdm_bridge.registry`: :func:`plant_names`, :func:`make_plant`, :func:`trim`):
:class:`~fdm_bridge.simplified.SimplifiedPlant` ("simplified", the paper's eqs. (2)-(7)) and
:class:`~fdm_bridge.jsbsim_plant.JSBSimPlant` ("jsbsim", one JSBSim instance per follower; over
processes :class:`~fdm_bridge.jsbsim_workers.ParallelJSBSimPlant`), each also built lateral for 3-D flight
(``make_plant(..., lateral=True)``: :class:`~fdm_bridge.simplified.SimplifiedLateralPlant`,
``JSBSimPlant(lateral=True)``; docs/flight-models.md, "The lateral plants").  Importing this package imports
every plant module, and each registers itself.  Only this package knows feet, slugs and JSBSim
property names.
"""

from fdm_bridge.airframe import Airframe, Environment, environment_at, load_airframe
from fdm_bridge.conventions import NOSE_UP_ELEVATOR_SIGN
from fdm_bridge.errors import AircraftLoadError, BridgeError, PropertyError, RateError, TrimError
from fdm_bridge.options import NativeTurbulence, PlantRates, RealismOptions
from fdm_bridge.plant import InitialConditions, Plant, PlantState, TrimmedStart
from fdm_bridge.registry import make_plant, plant_entry, plant_names, register_plant, trim

# The plants, each registering itself on import (in this order: plant_names()).
from fdm_bridge.simplified import SimplifiedLateralPlant, SimplifiedPlant, trim_simplified  # isort: skip
from fdm_bridge.jsbsim_plant import JSBSimPlant, trim_jsbsim  # isort: skip
from fdm_bridge.jsbsim_workers import ParallelJSBSimPlant  # isort: skip
from fdm_bridge.trim import TrimResult  # isort: skip

__all__ = [
    "AircraftLoadError",
    "Airframe",
    "BridgeError",
    "Environment",
    "InitialConditions",
    "JSBSimPlant",
    "NativeTurbulence",
    "ParallelJSBSimPlant",
    "NOSE_UP_ELEVATOR_SIGN",
    "Plant",
    "PlantRates",
    "PlantState",
    "PropertyError",
    "RateError",
    "RealismOptions",
    "SimplifiedLateralPlant",
    "SimplifiedPlant",
    "TrimError",
    "TrimResult",
    "TrimmedStart",
    "environment_at",
    "load_airframe",
    "make_plant",
    "plant_entry",
    "plant_names",
    "register_plant",
    "trim",
    "trim_jsbsim",
    "trim_simplified",
]
