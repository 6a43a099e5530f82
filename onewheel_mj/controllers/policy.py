"""A trained policy as a method: ``--method policy:FILE`` (``onewheel train`` writes FILE).

A policy file is a NumPy ``.npz`` archive (a zip, whatever its name says) that needs
nothing but NumPy to run: the actor's weights (a small MLP, ReLU hidden layers, a tanh
output scaled to volts), the observation's normalisation and a JSON header (``header``)
with the format and version, the observation layout (the sensors, in order, with the
bounds the environment clipped them to), the action's scale [V], the control step, and
what it was trained on: the task, its options, the rig and model of its spec, the
algorithm, the steps, the reward. :func:`save_policy` writes one atomically,
:func:`load_policy` reads and checks it.

The controller (:class:`PolicyController`) steps a batch (``batched=True``): the products
are row by row in a fixed order (:class:`~onewheel_mj.controllers.rowwise.RowMap`), so a
rig's numbers do not depend on its batch. What a run must share with the training, else
one :class:`~onewheel_mj.params.ParameterError` naming it: the observation layout (the
sensors a controller reads: a policy that observed the road input cannot run here) and
the loop that shapes the observations and actions (the control step, the rig's
``control_period``, ``sensor_cutoff``, ``sensor_order`` and ``sensor_delay``). Other rigs,
roads and model settings are what a robustness study varies: allowed.
"""

from __future__ import annotations

import functools
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from onewheel_mj.backends.base import SENSOR_FIELDS, SensorReading
from onewheel_mj.controllers.method import MethodInfo
from onewheel_mj.controllers.rowwise import RowMap
from onewheel_mj.params import ParameterError, RigParams

PREFIX = "policy:"
FORMAT = "onewheel-policy"
# Version 2 adds the action history; a policy without one is still written as version 1,
# so that readers of version 1 keep reading it (and refuse, by version, one they cannot run).
VERSION = 2
READS = (1, 2)
LOOP_FIELDS = ("control_period", "sensor_cutoff", "sensor_order", "sensor_delay")


@dataclass(frozen=True)
class Policy:
    """A deterministic actor and what it was trained on (the contents of a policy file).

    Attributes
    ----------
    weights, biases : tuple of ndarray
        Layer i maps x to ``weights[i] @ x + biases[i]`` (weights (out, in)); ReLU after
        every layer but the last, tanh after the last (one output).
    obs_keys : tuple of str
        The observation's entries, in order.
    obs_low, obs_high : ndarray
        The bounds the environment clipped each entry to.
    obs_mean, obs_scale : ndarray
        The normalisation: ``clip((clip(obs) - mean) / scale, -obs_clip, obs_clip)``.
    obs_clip : float
        Bound of a normalised entry.
    action_scale : float
        Volts for an output of 1 (the training rig's ``max_voltage``).
    control_dt : float
        The control step it was trained on [s].
    trained_on : dict
        Task, task options, rig, model, algorithm, steps, reward (JSON values).
    action_history : int
        The policy's own last actions (in [-1, 1], the newest first) it observes after the
        sensors, unnormalised (0: the sensors only; files without it have none).
    """

    weights: tuple
    biases: tuple
    obs_keys: tuple
    obs_low: np.ndarray
    obs_high: np.ndarray
    obs_mean: np.ndarray
    obs_scale: np.ndarray
    obs_clip: float = 10.0
    action_scale: float = 10.0
    control_dt: float = 0.01
    trained_on: dict = field(default_factory=dict)
    action_history: int = 0

    def header(self) -> dict:
        """The JSON header of the file."""
        return {"format": FORMAT, "version": VERSION if self.action_history else 1,
                "obs_keys": list(self.obs_keys),
                "obs_clip": self.obs_clip, "action_scale": self.action_scale,
                "control_dt": self.control_dt, "layers": len(self.weights),
                "action_history": self.action_history, "trained_on": self.trained_on}

    def act(self, observations: np.ndarray) -> np.ndarray:
        """Actions in [-1, 1], (..., 1), for observations (..., len(obs_keys)
        + action_history): the sensors, then the last actions."""
        dim = len(self.obs_keys)
        x = np.clip(observations[..., :dim], self.obs_low, self.obs_high)
        x = np.clip((x - self.obs_mean) / self.obs_scale, -self.obs_clip, self.obs_clip)
        x = np.concatenate([x, observations[..., dim:]], axis=-1)
        last = len(self.weights) - 1
        for i, (layer, b) in enumerate(zip(self._layers, self.biases, strict=True)):
            x = layer(x) + b
            x = np.tanh(x) if i == last else np.maximum(x, 0.0)
        return x

    @functools.cached_property
    def _layers(self) -> list[RowMap]:
        return [RowMap(w) for w in self.weights]


def save_policy(path: str | Path, policy: Policy) -> None:
    """Write ``policy`` to ``path`` atomically (an ``.npz`` archive, see the module)."""
    from onewheel_mj.outputs import open_output

    arrays = {"header": np.array(json.dumps(policy.header())),
              "obs_low": policy.obs_low, "obs_high": policy.obs_high,
              "obs_mean": policy.obs_mean, "obs_scale": policy.obs_scale}
    for i, (w, b) in enumerate(zip(policy.weights, policy.biases, strict=True)):
        arrays[f"w{i}"], arrays[f"b{i}"] = np.asarray(w, float), np.asarray(b, float)
    with open_output(path, "the policy file") as f:
        np.savez(f, **arrays)


def load_policy(path: str | Path) -> Policy:
    """The policy in ``path``; one ParameterError naming the file and what is wrong."""
    where = f"policy file {str(path)!r}"
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except FileNotFoundError:
        raise ParameterError(f"{where}: no such file") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ParameterError(f"{where}: not a policy archive ({exc})") from None
    if not isinstance(arrays, dict) or "header" not in arrays:
        raise ParameterError(f"{where}: not a policy archive (no header)")
    try:
        header = json.loads(str(arrays["header"]))
    except ValueError:
        raise ParameterError(f"{where}: its header is not JSON") from None
    if header.get("format") != FORMAT or header.get("version") not in READS:
        raise ParameterError(f"{where}: format {header.get('format')!r} version "
                             f"{header.get('version')!r}; this version reads {FORMAT!r} "
                             f"versions {', '.join(map(str, READS))}")
    return _from_arrays(where, header, arrays)


def _from_arrays(where: str, header: dict, arrays: dict) -> Policy:
    """The policy of a header and its arrays, their shapes checked."""
    try:
        n = int(header["layers"])
        weights = tuple(np.asarray(arrays[f"w{i}"], float) for i in range(n))
        biases = tuple(np.asarray(arrays[f"b{i}"], float) for i in range(n))
        keys = tuple(str(k) for k in header["obs_keys"])
        policy = Policy(weights, biases, keys, *(np.asarray(arrays[k], float) for k in
                        ("obs_low", "obs_high", "obs_mean", "obs_scale")),
                        float(header["obs_clip"]), float(header["action_scale"]),
                        float(header["control_dt"]), dict(header.get("trained_on", {})),
                        _history(header.get("action_history", 0)))
    except (KeyError, TypeError, ValueError) as exc:
        raise ParameterError(f"{where}: incomplete ({type(exc).__name__}: {exc})") from None
    width = len(keys) + policy.action_history
    inputs = f"{width} inputs ({len(keys)} observations, {policy.action_history} past actions)"
    for w, b in zip(weights, biases, strict=True):
        if w.ndim != 2 or w.shape[1] != width or b.shape != (w.shape[0],):
            raise ParameterError(f"{where}: layer shapes do not chain ({w.shape} after "
                                 f"{inputs})")
        width, inputs = w.shape[0], f"{w.shape[0]} inputs"
    vectors = (policy.obs_low, policy.obs_high, policy.obs_mean, policy.obs_scale)
    if width != 1 or n < 1 or any(v.shape != (len(keys),) for v in vectors):
        raise ParameterError(f"{where}: the actor must map {len(keys)} observations "
                             f"and {policy.action_history} past actions to one action")
    if not all(np.all(np.isfinite(a)) for a in (*weights, *biases, *vectors)) \
            or np.any(policy.obs_scale <= 0):
        raise ParameterError(f"{where}: weights or normalisation not finite (or a scale <= 0)")
    return policy


def with_history(obs: np.ndarray, history: np.ndarray) -> np.ndarray:
    """A policy's input: the observations (..., sensors), then its last actions
    (..., action_history), newest first. Training (``ActionHistory``) and the controller
    build it with this, so a policy runs on what it was trained on."""
    return np.concatenate([obs, history], axis=-1)


def shifted_in(history: np.ndarray, action: np.ndarray) -> np.ndarray:
    """``history`` (..., K >= 1) after ``action`` (...): it first, the oldest dropped."""
    return np.concatenate([action[..., None], history[..., :-1]], axis=-1)


def _history(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"action_history {value!r} is not an integer >= 0")
    return value


class PolicyController:
    """A :class:`Policy` as a controller: the sensors in the policy's order (then its own
    last ``action_history`` actions, zeros at the start), its action in volts
    (``action * action_scale``; the runner saturates it)."""

    road_estimate = float("nan")
    fuzzy_variable = float("nan")
    batched = True

    def __init__(self, policy: Policy, name: str) -> None:
        self.policy, self.name = policy, name
        self._fields = [SENSOR_FIELDS.index(k) for k in policy.obs_keys]
        self._history: np.ndarray | None = None

    def reset(self) -> None:
        """No actions taken yet."""
        self._history = None

    def step(self, reading: SensorReading) -> float | np.ndarray:
        values = [getattr(reading, SENSOR_FIELDS[i]) for i in self._fields]
        obs = np.stack(np.broadcast_arrays(*values), axis=-1).astype(float)
        k = self.policy.action_history
        if k:
            if self._history is None or self._history.shape[:-1] != obs.shape[:-1]:
                self._history = np.zeros((*obs.shape[:-1], k))
            obs = with_history(obs, self._history)
        action = self.policy.act(obs)[..., 0]
        if k:
            self._history = shifted_in(self._history, action)
        volts = action * self.policy.action_scale
        return float(volts) if np.ndim(volts) == 0 else volts


def check_compatible(policy: Policy, params: RigParams, where: str) -> None:
    """Refuse (one ParameterError) a run whose observations or loop differ from training."""
    from onewheel_mj.model import CONTROL_DT

    unread = [k for k in policy.obs_keys if k not in SENSOR_FIELDS]
    if unread:
        raise ParameterError(f"{where} observes {unread[0]!r}, which a controller does not "
                             f"read (it reads {', '.join(SENSOR_FIELDS)})")
    if policy.control_dt != CONTROL_DT:
        raise ParameterError(f"{where} was trained at a {policy.control_dt} s step; the "
                             f"rig's control step is {CONTROL_DT} s")
    trained = policy.trained_on.get("rig", {})
    for name in LOOP_FIELDS:
        if name in trained and trained[name] != getattr(params, name):
            raise ParameterError(f"{where} was trained with RigParams.{name}="
                                 f"{trained[name]!r}; this run has {getattr(params, name)!r}")


def policy_method(name: str) -> MethodInfo:
    """The method ``policy:FILE``: FILE loaded and checked now, its rig at each build."""
    path = name[len(PREFIX):]
    if not path:
        raise ParameterError(f"method {name!r}: give the file, policy:FILE")
    policy = load_policy(path)
    where = f"policy file {path!r}"

    def build(params: RigParams, _options) -> PolicyController:
        check_compatible(policy, params, where)
        return PolicyController(policy, name)

    algo = policy.trained_on.get("algo", "?")
    task = policy.trained_on.get("task", "?")
    return MethodInfo(name, f"trained policy ({algo} on {task})", None, build,
                      f"policy {Path(path).stem}", batched=True)

