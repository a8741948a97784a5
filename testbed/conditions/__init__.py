"""Real conditions a flight meets: wind (steady and 1-cos gusts), Dryden turbulence as one frozen field, sensors
(what the controller measures), late and lossy links, actuator faults, and the one seed rule that turns a
scenario's seed into its random streams.  It holds the scenario's ``disturbances:`` block as dataclasses
(``disturbances_block``) and its per-tick runtime (``flight_conditions``: the records and compiled steps the
closed loop calls every tick).  It sits just above ``files``: the scenario embeds its block and the flight builds
its runtime from it.
"""
