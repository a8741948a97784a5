"""Replays of a flown log: Tacview's ACMI 2.2 text (``acmi``, ``formation export``), the matplotlib animation
(``animation``, ``formation animate``) and what both need besides the log, the scenario's origin, names and radii
(``meta``).  It sits above ``analysis``, whose metrics and drawing functions it reuses.
"""
