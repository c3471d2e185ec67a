"""KLEIYN on PyBullet behind the driver topic contract: a second physics engine for the students."""
