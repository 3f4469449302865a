"""Unit conversions used across arcsec (one place; SI inside, these only at the edges)."""

import math

#: Radians in one arc-second, and arc-seconds in one radian.
RAD_PER_ARCSEC = math.pi / 648_000.0
ARCSEC_PER_RAD = 180 / math.pi * 3600
