"""Experiments built from many runs: calibration, the paper's reproduction, sweeps, comparisons."""
