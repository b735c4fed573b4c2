"""The radio links the lossy-link tests and benchmark use, and the missions they carry."""

from __future__ import annotations

from mavboat.link.emulator import Impairments
from mavboat.mavlink import mavlink
from mission.items import MissionItem

RADIO_DELAY_S = 0.05
"""One way through a SiK-like radio (its TDM windows), serial time aside."""
RADIO_JITTER_S = 0.01
RADIO_BYTES_PER_S = 5760.0
"""57600 baud, 8N1."""
RADIO_QUEUE_BYTES = 4096
LOSSLESS = Impairments(delay_s=RADIO_DELAY_S, jitter_s=RADIO_JITTER_S, bytes_per_s=RADIO_BYTES_PER_S,
                       queue_bytes=RADIO_QUEUE_BYTES)
LOSSY = Impairments(loss=0.3, duplicate=0.1, reorder=0.1, delay_s=RADIO_DELAY_S, jitter_s=RADIO_JITTER_S,
                    bytes_per_s=RADIO_BYTES_PER_S, queue_bytes=RADIO_QUEUE_BYTES)
"""30 % of datagrams lost each way, 10 % repeated, 10 % held back 50 ms (overtaken)."""
HOME_E7 = (439364450, 114654000)


def survey_mission(count: int, offset: int = 0) -> list[MissionItem]:
    """Home and ``count - 1`` waypoints a few metres apart on Lake Vicchio (``offset`` moves them)."""
    home = MissionItem(seq=0, frame=mavlink.MAV_FRAME_GLOBAL, command=mavlink.MAV_CMD_NAV_WAYPOINT,
                       x=HOME_E7[0], y=HOME_E7[1], z=0.0)
    legs = [MissionItem(seq=seq, frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, command=mavlink.MAV_CMD_NAV_WAYPOINT,
                        param2=2.0, x=HOME_E7[0] + 50 * seq + offset, y=HOME_E7[1] + 70 * seq, z=0.0)
            for seq in range(1, count)]
    return [home, *legs]
