"""Training checkpoints: everything a run needs to go on, written atomically.

A checkpoint is a pickle (read only checkpoints you wrote: unpickling runs code) of the
format tag, the run's configuration, the step count, the wall time, the curve, the
normalisation, the random states and the learner (:meth:`state_dict` of
:mod:`onewheel_mj.training.learners`: parameters, optimiser states, replay buffer). Resuming
refuses a checkpoint of another format or of another learner (one ParameterError naming
the field): the algorithm, task, environments, reward, normalisation, action scale,
networks, discount, minibatch and rollout must be the same.
"""

from __future__ import annotations

import pickle

from onewheel_mj.params import ParameterError, RigParams
from onewheel_mj.training.config import TrainConfig

FORMAT, VERSION = "onewheel-train-checkpoint", 1
# What a checkpoint written before a learner field existed was trained with.
OLD_DEFAULTS = {"action_history": 0}


def save(config: TrainConfig, run, learner) -> None:
    """Write the run's checkpoint to ``config.checkpoint_path()`` atomically."""
    from onewheel_mj.outputs import open_output

    data = {"format": FORMAT, "version": VERSION, "config": config.to_dict(),
            "steps": run.steps, "wall_s": run.elapsed(), "curve": run.curve,
            "norm": run.norm.state(), "rng": run.rng.bit_generator.state,
            "stats": {"returns": list(run.stats.returns), "js": list(run.stats.js),
                      "episodes": run.stats.episodes},
            "learner": learner.state_dict()}
    with open_output(config.checkpoint_path(), "the checkpoint") as f:
        pickle.dump(data, f, protocol=pickle.HIGHEST_PROTOCOL)


def load_checked(config: TrainConfig) -> dict:
    """The checkpoint of ``config``, refused (ParameterError) if it is missing, foreign, or
    of another learner."""
    path = config.checkpoint_path()
    try:
        with open(path, "rb") as f:
            data = pickle.load(f)
    except FileNotFoundError:
        raise ParameterError(f"--resume: no checkpoint {path!r}") from None
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError) as exc:
        raise ParameterError(f"--resume: {path!r} is not a checkpoint ({exc})") from None
    if not (isinstance(data, dict) and data.get("format") == FORMAT
            and data.get("version") == VERSION):
        raise ParameterError(f"--resume: {path!r} is not a {FORMAT} version {VERSION}")
    saved, asked = {**OLD_DEFAULTS, **data["config"]}, config.to_dict()
    for side in (saved, asked):  # None: the valve's whole range, as a run names it now
        if side["action_scale"] is None:
            side["action_scale"] = RigParams().actuator.max_voltage
    for name in TrainConfig.LEARNER_FIELDS:
        if saved.get(name) != asked[name]:
            flag = "--" + name.replace("_", "-")
            raise ParameterError(f"--resume: the checkpoint was trained with {flag} "
                                 f"{saved.get(name)!r}; this run asks {asked[name]!r}")
    if data["steps"] >= config.steps:
        raise ParameterError(f"--resume: the checkpoint has {data['steps']} steps already; "
                             f"ask --steps above that")
    return data


def restore(data: dict, run, learner) -> None:
    """Put a checked checkpoint's state into ``run`` and ``learner``."""
    from onewheel_mj.training.signals import ObsNorm

    run.steps, run.base_wall, run.curve = data["steps"], data["wall_s"], list(data["curve"])
    run.since = (run.steps, run.since[1])
    run.norm = ObsNorm.from_state(data["norm"])
    run.rng.bit_generator.state = data["rng"]
    stats = data["stats"]
    run.stats.returns.extend(stats["returns"])
    run.stats.js.extend(stats["js"])
    run.stats.episodes = stats["episodes"]
    learner.load_state_dict(data["learner"])
