"""The one exception for a refused mission or item, carrying its MAV_MISSION_RESULT."""


class MissionError(Exception):
    """A mission or mission item was refused.

    Attributes
    ----------
    result : int
        The MAV_MISSION_RESULT to put in MISSION_ACK (pymavlink ``MAV_MISSION_*`` value).
    seq : int | None
        The item at fault, or None when the fault belongs to the whole mission.
    message : str
        A short reason, sized for a STATUSTEXT (about 50 characters), e.g.
        ``"item 5: DO_JUMP to missing item 9"``. This is also ``str(error)``.
    detail : str
        A longer explanation for logs; equal to ``message`` when there is nothing to add.
    """

    def __init__(self, result: int, seq: int | None, message: str, detail: str | None = None) -> None:
        super().__init__(message)
        self.result = result
        self.seq = seq
        self.message = message
        self.detail = detail if detail is not None else message


class MissionFileError(ValueError):
    """A mission file cannot be read or written; the message names the file and the place.

    Attributes
    ----------
    reason : str
        What is wrong, without the place.
    source : str | None
        The file (or ``"<text>"``), when known.
    location : str | None
        Where in it: ``"line 4"`` for QGC WPL, ``"mission.items[2]"`` for a ``.plan``.
    """

    def __init__(self, reason: str, *, source: str | None = None, location: str | None = None) -> None:
        self.reason = reason
        self.source = source
        self.location = location
        where = " ".join(part for part in (source, location) if part)
        super().__init__(f"{where}: {reason}" if where else reason)
