"""Robots behind one action interface: the Drake digital twin, later real robots."""
