"""The testbed around the controller and the plants: everything that turns a scenario file into a flight, its
files and the studies built on many flights.  It is laid out in sub-packages along a flight's flow: ``files``,
``conditions``, ``scenario``, ``plan``, ``flight``, ``analysis``, ``replay``, ``campaigns``, ``studies``, ``cli``
(README, "What is here", says what each holds; the layers contract in ``pyproject.toml`` says which may import
which).
"""
