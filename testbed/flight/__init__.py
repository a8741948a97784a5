"""One flight, from its plan to its result: the run (``run``: build the plant and the controller, fly, summarise,
write the files), the one closed loop (``closed_loop``: read, envelope, conditions, control, log, hold per tick),
the typed :class:`~testbed.flight.result.FlightResult` it returns (status, divergence, summary), SIGINT and
SIGTERM as one clean interruption (``interrupts``) and the progress bars (``progress``).  It sits above ``plan``,
and above ``analysis`` and ``replay``, which it calls to summarise its log and write its replay.
"""
