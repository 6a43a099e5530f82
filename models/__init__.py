"""MJCF models of the rig, shipped as package data of onewheel_mj.models."""
