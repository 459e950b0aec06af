"""Perception: from a SensorFrame to the flags and values the behaviours read."""
