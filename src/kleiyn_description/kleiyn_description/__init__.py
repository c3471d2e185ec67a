"""KLEIYN robot description: MJCF, URDF and the facts they are made from."""
