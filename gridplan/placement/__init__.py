"""Sensing-location placement: Randomized Dual Sampling and Boundary Placement."""
