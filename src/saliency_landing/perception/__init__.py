"""Perception: saliency, learned appearance, objects of interest, tracking, the H-pad detector, marker pose.

Pure functions and small classes over numpy arrays (BGR ``uint8`` images); no I/O.
"""
