"""The ``formation`` command line (``main``), the top layer: it parses arguments, calls the layers below and turns
their errors into one-line messages and the exit codes of docs/errors.md.
"""
