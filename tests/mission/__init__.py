"""Tests of the mission package."""
