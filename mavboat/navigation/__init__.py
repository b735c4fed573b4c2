"""Guidance: from the current leg and the boat's state to a desired heading and speed.

Two navigators stand behind one small interface (``Navigator``): the default line-of-sight
path follower, and the seed thesis' bearing-to-point navigator kept as the measured baseline.
"""
