"""The flight plan: everything decided about a flight before it flies, once.  From a loaded scenario it plans the
formation (``formation``: assignment, paths, eps_bar_i, c_i, free or synchronised timing), derives the controller's
defaults from the airframe and the formation (``derived_defaults``, with the nominal model of ``nominal``), runs
the pre-flight check (``preflight``, the findings ``formation check`` prints) and hands all of it on as one
:class:`~testbed.plan.flight_plan.FlightPlan`.  The flight, ``formation check``, the suite and a sweep's runs all
read that plan; none of them plans again.
"""
