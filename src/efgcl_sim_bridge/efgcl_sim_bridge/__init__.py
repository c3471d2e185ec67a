"""MuJoCo hardware-in-the-loop bridge for KLEIYN."""
