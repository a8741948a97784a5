"""An independent reading of the aircraft XML, for tests: ElementTree and SI units, no JSBSim.

The project reads the airframe back through JSBSim (``fdm_bridge.airframe``);
tests compare that against this plain parse of the same file.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from aircraft import aircraft_root

UNIT_TO_SI = {
    "M": 1.0,
    "M2": 1.0,
    "KG": 1.0,
    "KG*M2": 1.0,
    "SLUG*FT2": 4.4482216152605 * 0.3048,
}  # lbf s^2 ft = (N / 0.3048 m) s^2 ... exact


def xml_path(name: str = "aerosonde") -> Path:
    return aircraft_root() / name / f"{name}.xml"


def declared_properties(name: str = "aerosonde") -> dict[str, float]:
    """Every ``<property value="...">name</property>`` of the XML."""
    root = ET.parse(xml_path(name)).getroot()
    return {el.text.strip(): float(el.attrib["value"]) for el in root.iter("property") if "value" in el.attrib}


def _si(root: ET.Element, path: str) -> float:
    el = root.find(path)
    return float(el.text) * UNIT_TO_SI[el.attrib["unit"]]


def metrics(name: str = "aerosonde") -> dict[str, float]:
    root = ET.parse(xml_path(name)).getroot()
    return {
        "mass_kg": _si(root, "mass_balance/emptywt"),
        "iyy_kg_m2": _si(root, "mass_balance/iyy"),
        "wing_area_m2": _si(root, "metrics/wingarea"),
        "span_m": _si(root, "metrics/wingspan"),
        "chord_m": _si(root, "metrics/chord"),
    }
