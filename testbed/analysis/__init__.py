"""What a log says, after the flight: the metrics (separation, collisions, convergence, inputs, prescribed
performance and the regions Omega_ib) and the summary built from them (``metrics``), the figures after the paper's
(``plots``) and ``formation analyze``, which recomputes both from a log file alone (``analyze_log``).  It reads
logs only, never a plant, so the flight and the replays build on it.
"""
