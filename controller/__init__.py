"""Pure numeric core of the paper's distributed formation controller.

Arrays, parameter records and structured state in, commands out: every equation is one
per-follower function compiled by numba (:mod:`controller.jit`).  Nothing here imports
``jsbsim``, ``fdm_bridge`` or ``testbed`` (an import-linter contract and a test enforce it).
"""
