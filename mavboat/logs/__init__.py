"""Run logs: the telemetry log (.tlog), the state log, run folders, and reading them back.

Writing happens in the vehicle loop and must never stop the boat: every writer buffers,
writes whole records in blocks, and on a write error logs once and goes quiet. Reading
is for the tools (``mavboat plot``, ``mavboat replay``, benchmarks) and warns about a
damaged or truncated file instead of failing on it.
"""
