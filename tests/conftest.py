"""Shared test setup: no display on CI machines, so keep dm_control/MuJoCo from opening one."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
