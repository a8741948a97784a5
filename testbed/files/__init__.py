"""Files, the bottom layer: reading what a user hands the testbed (a file by name, checked and size-limited before
it is read, and YAML with limits on depth, aliases and repeated keys), writing what it produces (an output folder
checked before any work, one run per folder, every file written whole by a rename) and the log's CSV format (the
column order, the lossless incremental writer, the reader and the in-memory log).  Every other layer reads and
writes through it; it knows nothing of scenarios or flights.
"""
