"""Simulation backends: the MuJoCo rig and the ideal ODEs, behind one interface (base)."""
