"""The scenario, what one formation flight is: the spec as frozen dataclasses (``spec``), loading a YAML file with
its ``base:`` chain (``loading``, with ``schema`` building the dataclass tree and refusing unknown keys and wrong
types), every field checked against its range and the fields it depends on (``validation``), dotted field paths
into a scenario's mapping for sweeps (``field_paths``) and where the paper's flat frame lies on the Earth
(``geodesy``, the origin).  Loading checks fields only; what needs the formation planned is ``plan``'s, next above.
"""
