"""saliency-landing: bring a multirotor UAV back to the helipad on its ASV and land it there.

Units are SI throughout (metres, seconds, radians); degrees appear only in files
written for people and in CLI options. The world frame is local ENU with its origin
at the helipad's position at takeoff. Images are ``HxWx3 uint8`` BGR arrays.
"""

__version__ = "0.1.0"
