"""Attitude and speed control: from a desired heading and speed to rudder and throttle."""
