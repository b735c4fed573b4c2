"""Mission logic and files for mavboat: pure code, no links and no clock of its own.

Modules
-------
mission_type  ``MissionType``: MISSION, FENCE, RALLY (MAV_MISSION_TYPE values)
items       the frozen mission model (``MissionItem``, ``Mission``, ``MissionSet``)
errors      ``MissionError`` (with its MAV_MISSION_RESULT) and ``MissionFileError``
frames      MAV_FRAME groups (global frames and their ``_INT`` twins)
commands    which MAV_CMD each mission type accepts, and their kinds (NAV, DO, ...)
validation  every refusal with its MAV_MISSION_RESULT (``validate_item``, ``validate_mission``)
geodesy     WGS-84 local tangent plane, geodesic distance and bearing
legs        a leg of the route and the arrival test (radius or finish line)
events      what the sequencer reports (item reached, jump taken, ...)
sequencer   the pure state machine that runs a mission from fed position and time
builders    small constructors for common items, and the seed's "N cycles" mission
wpl, plan   QGC WPL 110 and QGroundControl ``.plan`` files, read and written
number_format  exact text forms of coordinates and floats for those files
files       ``load_mission_file``: pick the reader from the content or the extension
store       atomic persistence of the accepted missions
lake_vicchio  the seed's test mission on Lake Vicchio, shipped in ``examples/``
"""
