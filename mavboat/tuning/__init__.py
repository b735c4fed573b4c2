"""``mavboat tune``: identify a hull from a tuning run's log and derive the control gains from it.

``plan`` says what the tuning run does (throttle holds, rudder doublets), ``driver`` flies it
over MAVLink in MANUAL with RC overrides, ``segments`` finds those holds again in any state
log, ``first_order`` fits them, ``gains`` turns the fits into parameters, ``analysis`` ties
it together for a log and ``report`` prints and writes the result.
"""
