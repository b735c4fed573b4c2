"""Shared test set-up: MAVLink 2 before pymavlink loads, matplotlib without a screen."""

import os

os.environ.setdefault("MAVLINK20", "1")
os.environ.setdefault("MPLBACKEND", "Agg")
