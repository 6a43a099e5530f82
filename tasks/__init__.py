"""dm-control tasks on the one-wheel car rig, for controller studies (suite style).

Installed as ``onewheel_mj.tasks``. The manual (tasks, action and observation
tables, reward, episode end, arguments, callbacks) is the docstring of
:mod:`onewheel_mj.tasks.onewheel`::

    from onewheel_mj import tasks
    env = tasks.load("random_5hz", task_kwargs={"random": 0, "time_limit": 12.0})
    result = tasks.run_policy(env, "A")       # the project's controllers as policies
    result.rms["body_acc"], result.rms["J"]
    env.close()                               # releases the rig's MuJoCo callbacks

``ALL_TASKS`` names the tasks; ``SUITE`` is their ``containers.TaggedTasks``
registry (tags: ``random``, ``paper``, ``transient``, ``sweep``).

The tasks simulate; they do not render. On a machine without a display and
without ``MUJOCO_GL`` set, importing this package sets ``MUJOCO_GL=disable``
before dm_control loads, so that dm_control does not try (and warn about) a
GLFW window; set ``MUJOCO_GL=egl`` or ``osmesa`` yourself to render offscreen.
"""

import os

if "MUJOCO_GL" not in os.environ and not (
    os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
):
    os.environ["MUJOCO_GL"] = "disable"

from onewheel_mj.tasks.onewheel import (  # noqa: E402
    ALL_TASKS,
    OBSERVATION_KEYS,
    REWARD_SCALE,
    SUITE,
    OneWheel,
    Physics,
    RigEnvironment,
    load,
)
from onewheel_mj.tasks.policies import (  # noqa: E402
    ControllerPolicy,
    TaskBackend,
    reading_from_observation,
    run_policy,
)

__all__ = [
    "ALL_TASKS",
    "OBSERVATION_KEYS",
    "REWARD_SCALE",
    "SUITE",
    "ControllerPolicy",
    "OneWheel",
    "Physics",
    "RigEnvironment",
    "TaskBackend",
    "load",
    "reading_from_observation",
    "run_policy",
]
