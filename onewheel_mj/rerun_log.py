"""Rerun recordings of rig runs: the only module of the project that imports ``rerun``.

Rerun's API changes between minor versions; this module is written against
rerun-sdk 0.41 (pinned ``>=0.41,<0.42`` in pyproject.toml).

Typical use (what ``onewheel run --rerun-save run.rrd`` / ``--rerun-live`` do)::

    from onewheel_mj import run
    from onewheel_mj.rerun_log import RerunRecorder, check_output_path

    path = check_output_path("run.rrd")            # fails before the run starts
    with RerunRecorder(model_options, save_path=path, live=False) as rec:
        result = run(method="A", on_record=rec.on_record)   # streamed in batches
        rec.log_result(result)                     # the rest, plus the run's metadata

``log_result`` alone (without ``on_record``) logs a finished run in one go,
which is the cheapest way to write a file. Each recorder holds one run in its
own :class:`rerun.RecordingStream`; the user's global Rerun recording is never
touched.

What a recording holds (entity paths; timeline ``sim_time``, a duration in
simulated seconds since the start of the simulation, so a record after the 2 s
settling run starts at 2.00 s; one row per 10 ms sample):

==============================  ===========================================================
``rig``                         3D scene root, Z up (static ViewCoordinates)
``rig/world/<geom>``            fixed geoms of the MJCF: ``floor``, ``pole_left``, ``pole_right``
``rig/<body>``                  ``rig/table``, ``rig/wheel``, ``rig/body``: Transform3D whose
                                translation is the body's rest position + (0, 0, scale * z)
                                with z = z3, z2, z1 (``table_disp``, ``wheel_disp``, ``body_disp``)
``rig/<body>/<geom>``           the body's geoms from the MJCF (boxes, cylinders, capsules,
                                spheres), static, in the body's frame (``rig/body/body_block``,
                                ``rig/wheel/tyre``, ``rig/table/table_plate``, ...)
``rig/springs/support``         coil ground_anchor -> table_bottom: support spring K
``rig/springs/suspension``      coil wheel_top -> body_bottom: suspension springs k1 (+ k1')
``rig/springs/tyre``            the tyre's air spring k2' as a solid cylinder (bellows) filling
                                table_top -> wheel_bottom, so the wheel stands on the table
``rig/springs/<spring>``        each spring's shape is logged once (static, unit length along
                                +z) and moved by a Transform3D per sample: translation = its
                                lower site, scale z = the sites' distance (Rerun's MJCF/URDF
                                loaders' way: geometry once, then transforms)
``rig/body/cylinder_barrel``    pneumatic cylinder: barrel fixed to the body and rod fixed to
``rig/wheel/cylinder_rod``      the wheel (static, they move with their bodies)
``rig/actuator/force``          Arrows3D beside the body (+u) and beside the wheel (-u),
                                length = ``force_arrow_scale`` [m/N] * u
``signals/body_acc``            z1'' [m/s^2]   (Scalars; SeriesLines styling, static)
``signals/body_vel``            z1' [m/s]
``signals/body_disp``           z1 [m]
``signals/susp_defl``           z1 - z2 [m]
``signals/tyre_defl``           z2 - w [m]
``signals/force``               u, applied actuator force [N]
``signals/valve_voltage``       v, applied (saturated) valve voltage [V]
``road/w``, ``road/w_hat``      road input w = fe/K and the observer's estimate [m], one plot
``controller/s``                fuzzy variable s [-]
``run/metadata``                TextDocument (markdown, static): method, seed, excitation,
                                friction, RMS table and J, drawing scales
==============================  ===========================================================

Samples that are NaN (``road_hat`` without an observer, ``fuzzy_s`` without a
fuzzy controller) are not logged, so ``road/w_hat`` and ``controller/s`` exist
only for methods that produce them. The displacements are millimetres on a 1 m
rig, 1-2 pixels at true scale: the drawing multiplies them by
``displacement_scale`` (default :data:`DEFAULT_DISPLACEMENT_SCALE`, ``--rerun-scale``),
stated in the 3D view's name and in ``run/metadata``.

The file is written atomically: the sink writes a temporary file beside the target, which
:meth:`RerunRecorder.close` flushes with a bounded wait, verifies with ``rerun rrd verify``
and renames into place; a recording that is not fully written raises
:class:`RecordingIncomplete` and leaves no file under the target's name.
:class:`StudyRecorder` writes the runs of a study into one recording, each method and seed
in its own subtree, with a blueprint overlaying the methods' body acceleration.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import socket
import subprocess
import sys
import warnings
from dataclasses import dataclass
from importlib import util as importlib_util
from pathlib import Path
from urllib.parse import urlsplit

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from onewheel_mj.errors import (  # noqa: F401 (raised here, re-exported)
    RecordingIncomplete,
    RerunUnavailable,
)
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.model import ModelOptions, build_model
from onewheel_mj.params import ParameterError

TIMELINE = "sim_time"
DEFAULT_BATCH = 50  # samples per send_columns batch in on_record (0.5 s of simulated time)
DEFAULT_FORCE_ARROW_SCALE = 2e-3  # m/N: 77 N (1 V, settled) draws a 15 cm arrow; 26 N RMS ~ 5 cm
DEFAULT_GRPC_PORT = 9876
DEFAULT_DISPLACEMENT_SCALE = 20.0  # the largest displacements (~7 mm) drawn as ~15 cm
DEFAULT_FLUSH_TIMEOUT = 30.0  # s: the longest close() waits for the file to be written
METADATA_ENTITY = "run/metadata"



@dataclass(frozen=True)
class Signal:
    """A recorded series shown as a time-series plot."""

    key: str  # RunResult.series name
    entity: str
    label: str  # legend name, with the unit
    color: tuple[int, int, int]


SIGNALS = (
    Signal("body_acc", "signals/body_acc", "z1'' body acceleration [m/s²]", (228, 26, 28)),
    Signal("body_vel", "signals/body_vel", "z1' body velocity [m/s]", (55, 126, 184)),
    Signal("body_disp", "signals/body_disp", "z1 body displacement [m]", (77, 175, 74)),
    Signal("susp_defl", "signals/susp_defl", "z1 - z2 suspension deflection [m]", (152, 78, 163)),
    Signal("tyre_defl", "signals/tyre_defl", "z2 - w tyre deflection [m]", (255, 127, 0)),
    Signal("force", "signals/force", "u actuator force (applied) [N]", (166, 86, 40)),
    Signal("valve_voltage", "signals/valve_voltage", "v valve voltage (applied) [V]",
           (247, 129, 191)),
    Signal("road", "road/w", "w road input [m]", (80, 80, 80)),
    Signal("road_hat", "road/w_hat", "ŵ observer estimate [m]", (0, 170, 170)),
    Signal("fuzzy_s", "controller/s", "s fuzzy variable [-]", (200, 160, 0)),
)

# Moving bodies of the MJCF -> the recorded displacement that moves them.
BODY_SERIES = {"table": "table_disp", "wheel": "wheel_disp", "body": "body_disp"}


@dataclass(frozen=True)
class Coil:
    """A spring drawn as a helix between two sites (lower, upper)."""

    entity: str
    lower: str
    upper: str
    radius: float  # m, coil radius (drawing only)
    turns: int  # 0: a solid cylinder (the tyre's air spring), not a coil
    color: tuple[int, int, int]

    def shape(self):
        """The spring at unit length along +z from its lower site, logged once."""
        if self.turns == 0:
            return rr.Cylinders3D(lengths=[1.0], radii=[self.radius], centers=[[0, 0, 0.5]],
                                  colors=[self.color], fill_mode=rr.components.FillMode.Solid)
        unit = _helix(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]), self.radius, self.turns)
        return rr.LineStrips3D(unit, radii=[0.004], colors=[self.color])


COILS = (
    Coil("rig/springs/support", "ground_anchor", "table_bottom", 0.06, 6, (90, 160, 230)),
    Coil("rig/springs/tyre", "table_top", "wheel_bottom", 0.07, 0, (45, 45, 45)),
    Coil("rig/springs/suspension", "wheel_top", "body_bottom", 0.07, 8, (60, 200, 90)),
)
BARREL_ENTITY = "rig/body/cylinder_barrel"
ROD_ENTITY = "rig/wheel/cylinder_rod"
CYLINDER_SITES = ("wheel_top", "body_bottom")  # rod end on the wheel, barrel end on the body
CYLINDER_OVERLAP = 0.6  # barrel and rod each span this fraction of the rest gap
FORCE_ENTITY = "rig/actuator/force"
FORCE_SIDE_OFFSET = 0.35  # m in x: arrows drawn beside the rig, outside the poles (x = +-0.25)
POINTS_PER_TURN = 12


# --------------------------------------------------------------------------- paths


def check_output_path(path: str | os.PathLike) -> Path:
    """The absolute path of a ``.rrd`` file that can be written, or a :class:`ParameterError`.

    Call it before a run starts. An existing file is accepted (it will be
    overwritten) and left untouched here; a new file is created and removed
    again to prove the directory is writable, so nothing is left behind.
    """
    p = Path(path).expanduser()
    what = f"cannot write the Rerun recording {str(path)!r}"
    if p.suffix.lower() != ".rrd":
        raise ParameterError(f"{what}: the file name must end in .rrd")
    p = p.absolute()
    if p.is_dir():
        raise ParameterError(f"{what}: it is a directory")
    parent = p.parent
    if not parent.exists():
        raise ParameterError(f"{what}: directory {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise ParameterError(f"{what}: {str(parent)!r} is not a directory")
    try:
        if p.exists():
            with open(p, "ab"):  # opens for writing without truncating
                pass
        else:
            with open(p, "xb"):
                pass
            p.unlink()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ParameterError(f"{what}: {reason.lower()}") from None
    return p


def rerun_executable() -> str:
    """Path of the Rerun CLI/viewer: ``rerun`` on PATH, else the binary bundled with rerun-sdk."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return override
    found = shutil.which("rerun")
    if found:
        return found
    spec = importlib_util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        bundled = Path(spec.origin).parent / ("rerun.exe" if sys.platform == "win32" else "rerun")
        if bundled.is_file():
            return str(bundled)
    raise RerunUnavailable(
        "the Rerun viewer executable was not found: install it with "
        "`pip install 'rerun-sdk>=0.41,<0.42'` (it bundles `rerun`) or put `rerun` on PATH"
    )


def _temp_beside(path: Path) -> Path:
    """A new temporary file name beside ``path`` (created empty, as atomic_file does)."""
    import tempfile

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # as open() would create it, not mkstemp's 0600
    return Path(tmp)


def _publish(tmp: Path, target: Path, flush_error: str | None, timeout: float) -> None:
    """Verify the written temporary file and rename it to ``target``; else remove it and
    raise :class:`RecordingIncomplete`."""
    try:
        problem = verify_recording(tmp)
        if problem is not None:
            if flush_error:
                problem += f"; the flush (at most {timeout:g} s) failed: {flush_error}"
            raise RecordingIncomplete(f"the Rerun recording {str(target)!r} was not "
                                      f"written completely: {problem}")
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def verify_recording(path: str | os.PathLike, timeout: float = 60.0) -> str | None:
    """None if ``path`` is a complete, loadable recording (``rerun rrd verify``), else one
    line saying why not."""
    p = Path(path)
    if not p.is_file():
        return "no such file"
    if p.stat().st_size == 0:
        return "the file is empty"
    try:
        done = subprocess.run([rerun_executable(), "rrd", "verify", str(p)],
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"rerun rrd verify did not finish within {timeout:g} s"
    except OSError as exc:
        return f"cannot run rerun rrd verify: {exc.strerror}"
    text = (done.stdout + done.stderr).strip()
    if done.returncode != 0 or "1 file verified without error" not in text:
        lines = [ln for ln in text.splitlines() if ln.strip()]
        why = next((ln for ln in lines if "rrd" in ln.lower() and ":" in ln),
                   lines[-1] if lines else f"exit code {done.returncode}")
        return f"not a valid Rerun recording ({why.strip()})"
    return None


def rrd_print(path: str | os.PathLike, verbose: int = 0, timeout: float = 60.0) -> str:
    """The text of ``rerun rrd print`` (``-v`` repeated ``verbose`` times) of a recording:
    Rerun's own reading of the file, for checks and tests."""
    flags = ["-" + "v" * verbose] if verbose else []
    done = subprocess.run([rerun_executable(), "rrd", "print", *flags, str(path)],
                          capture_output=True, text=True, timeout=timeout, check=True)
    return done.stdout


def rrd_entities(path: str | os.PathLike) -> set[str]:
    """The entity paths of a recording's data and blueprint stores, as Rerun reads them."""
    out = set()
    for line in rrd_print(path).splitlines():
        if line.startswith("Chunk(") and " - /" in line:
            out.add(line.split(" - ", 1)[1].split(" - ", 1)[0].strip())
    return out


def _require_display(what: str) -> None:
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise RerunUnavailable(
            f"{what} needs a graphical display (neither DISPLAY nor WAYLAND_DISPLAY is set); "
            "save a recording with --rerun-save and open it elsewhere, or stream to a running "
            "viewer by URL (rerun+http://HOST:PORT/proxy)"
        )


def replay(path: str | os.PathLike, *, wait: bool = False, executable: str | None = None):
    """Open a recording in the Rerun viewer (runs ``rerun PATH``).

    Returns the viewer's :class:`subprocess.Popen` (``wait=False``) or its exit
    code (``wait=True``). Raises :class:`ParameterError` if the file does not
    exist or is not a complete recording (``rerun rrd verify``, before any viewer
    starts) and :class:`RerunUnavailable` if the viewer cannot be started.
    """
    p = Path(path).expanduser()
    if not p.is_file():
        raise ParameterError(f"cannot replay {str(path)!r}: no such file")
    exe = executable or rerun_executable()
    problem = verify_recording(p)
    if problem is not None:
        raise ParameterError(f"cannot replay {str(path)!r}: {problem}")
    _require_display("the Rerun viewer")
    try:
        proc = subprocess.Popen([exe, str(p)])
    except OSError as exc:
        raise RerunUnavailable(f"cannot start the Rerun viewer {exe!r}: {exc.strerror}") from None
    return proc.wait() if wait else proc


def _grpc_url(live: bool | str | int) -> str:
    if isinstance(live, bool):
        return f"rerun+http://127.0.0.1:{DEFAULT_GRPC_PORT}/proxy"
    if isinstance(live, int):
        return f"rerun+http://127.0.0.1:{live}/proxy"
    if "://" not in live:  # "host:port"
        return f"rerun+http://{live}/proxy"
    return live


def _reachable(url: str, timeout: float = 1.0) -> bool:
    parts = urlsplit(url)
    host = parts.hostname or "127.0.0.1"
    port = parts.port or (443 if parts.scheme in ("rerun", "rerun+https") else DEFAULT_GRPC_PORT)
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


# --------------------------------------------------------------------------- geometry


def _quat_xyzw(mat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(mat, dtype=float).reshape(9))
    return np.array([q[1], q[2], q[3], q[0]])  # MuJoCo wxyz -> Rerun xyzw


def _rgb(rgba: np.ndarray) -> list[int]:
    return [int(round(255 * float(c))) for c in rgba]


class RigDrawing:
    """Static geometry of the rig and the rest positions of its moving parts, from an MjModel."""

    def __init__(self, model: mujoco.MjModel) -> None:
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)  # rest pose (qpos0: every spring at rest)
        self.model = model
        body_names = [model.body(i).name for i in range(model.nbody)]
        missing = [name for name in BODY_SERIES if name not in body_names]
        if missing:
            raise ValueError(f"the model has no body {missing[0]!r}: not the onewheel rig")
        self.rest = {name: data.xpos[model.body(name).id].copy() for name in BODY_SERIES}
        self.site_rest, self.site_root = {}, {}
        for i in range(model.nsite):
            name = model.site(i).name
            self.site_rest[name] = data.site_xpos[i].copy()
            root = int(model.body_rootid[model.site_bodyid[i]])
            self.site_root[name] = body_names[root] if root else None
        self.geoms = []  # (entity, archetype)
        self.skipped = []
        for g in range(model.ngeom):
            self._add_geom(model, data, g, body_names)

    def _add_geom(self, model, data, g: int, body_names: list[str]) -> None:
        if model.geom_group[g] >= 3:  # hidden by default in MuJoCo's viewer too
            return
        name = model.geom(g).name or f"geom{g}"
        root = int(model.body_rootid[model.geom_bodyid[g]])
        matid = int(model.geom_matid[g])
        rgba = model.mat_rgba[matid] if matid >= 0 else model.geom_rgba[g]
        if rgba[3] <= 0:
            return
        if root == 0:
            entity, origin = f"rig/world/{name}", np.zeros(3)
        else:
            entity, origin = f"rig/{body_names[root]}/{name}", data.xpos[root]
        # Pose relative to the root body, in world-aligned axes (the root only translates).
        pos = data.geom_xpos[g] - origin
        quat = _quat_xyzw(data.geom_xmat[g])
        size = model.geom_size[g]
        color = _rgb(rgba)
        kind = mujoco.mjtGeom(int(model.geom_type[g]))
        solid = rr.components.FillMode.Solid
        if kind == mujoco.mjtGeom.mjGEOM_PLANE:
            half = [size[0] or 1.0, size[1] or 1.0, 1e-3]
            arch = rr.Boxes3D(half_sizes=[half], centers=[pos - [0, 0, 1e-3]], quaternions=[quat],
                              colors=[[60, 80, 100, 255]], fill_mode=solid)
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            arch = rr.Boxes3D(half_sizes=[size], centers=[pos], quaternions=[quat],
                              colors=[color], fill_mode=solid)
        elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            arch = rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], centers=[pos],
                                  quaternions=[quat], colors=[color], fill_mode=solid)
        elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            # Rerun's capsule starts at its translation and runs along +z; MuJoCo's is centred.
            axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
            arch = rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]],
                                 translations=[pos - size[1] * axis], quaternions=[quat],
                                 colors=[color], fill_mode=solid)
        elif kind in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID):
            half = [size[0]] * 3 if kind == mujoco.mjtGeom.mjGEOM_SPHERE else size
            arch = rr.Ellipsoids3D(half_sizes=[half], centers=[pos], quaternions=[quat],
                                   colors=[color], fill_mode=solid)
        else:
            self.skipped.append(name)
            return
        self.geoms.append((entity, arch))

    def site_positions(self, site: str, series: dict, rows: slice, scale: float) -> np.ndarray:
        """World positions (n, 3) of ``site`` over ``rows``, displacements times ``scale``."""
        n = len(series["t"][rows])
        out = np.repeat(self.site_rest[site][None, :], n, axis=0)
        root = self.site_root[site]
        if root is not None:
            out[:, 2] += scale * np.asarray(series[BODY_SERIES[root]][rows], dtype=float)
        return out


def _helix(lower: np.ndarray, upper: np.ndarray, radius: float, turns: int) -> np.ndarray:
    """Coil points (n, m, 3) from each lower to each upper point (vertical springs)."""
    s = np.linspace(0.0, 1.0, turns * POINTS_PER_TURN + 1)
    phase = 2 * math.pi * turns * s
    ring = np.stack([radius * np.cos(phase), radius * np.sin(phase), np.zeros_like(s)], axis=1)
    body = lower[:, None, :] + s[None, :, None] * (upper - lower)[:, None, :] + ring[None]
    # Start and end on the sites themselves.
    return np.concatenate([lower[:, None, :], body, upper[:, None, :]], axis=1)


# --------------------------------------------------------------------------- recorder


def _to_model(model) -> mujoco.MjModel:
    if model is None:
        return build_model(ModelOptions())
    if isinstance(model, ModelOptions):
        return build_model(model)
    if isinstance(model, mujoco.MjModel):
        return model
    raise TypeError(f"model must be a mujoco.MjModel or ModelOptions, got {type(model).__name__}")


def _time_column(t: np.ndarray) -> rr.TimeColumn:
    # Whole nanoseconds, rounded: Rerun's float path truncates (2.01 s -> 2.009999999 s).
    ns = np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


class _Published:
    """The teardown a recording written to a temporary file shares (:class:`RerunRecorder`,
    :class:`StudyRecorder`): ``close`` sends what is left (:meth:`_send_last`), flushes
    (waiting at most ``timeout`` s, default ``flush_timeout``), disconnects, then verifies
    the file and renames it into place (:func:`_publish`); a ``with`` block that fails
    writes nothing. Needs ``rec``, ``_closed``, ``flush_timeout``, ``_tmp_path`` (None:
    no file) and ``save_path``."""

    # a failed flush warns (a live viewer that went away fails it too: the file decides)
    _warn_on_flush_failure = True

    def _send_last(self) -> None:
        """What is still to be sent before the flush."""

    def close(self, timeout: float | None = None) -> None:
        """Send what is left, flush (bounded), verify the file and rename it into place.

        Raises :class:`RecordingIncomplete` (no file left under the target's name) if the
        flush failed or timed out or the file does not verify. A live viewer that went away
        only warns: the file is what must not be lost.
        """
        if self._closed:
            return
        self._closed = True
        timeout = self.flush_timeout if timeout is None else float(timeout)
        flush_error = None
        try:
            self._send_last()
            self.rec.flush(timeout_sec=timeout)
        except Exception as exc:  # noqa: BLE001 (Rerun raises plain exceptions)
            flush_error = str(exc)
            if self._warn_on_flush_failure:
                warnings.warn(f"Rerun flush failed: {exc}", stacklevel=2)
        finally:
            self.rec.disconnect()
        if self._tmp_path is not None:
            _publish(self._tmp_path, self.save_path, flush_error, timeout)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is not None and not self._closed:  # the block failed: write nothing
            self._closed = True
            self.rec.disconnect()
            if self._tmp_path is not None and self._tmp_path.exists():
                self._tmp_path.unlink()
            return
        self.close()


class RerunRecorder(_Published):
    """Write one run of the rig to a ``.rrd`` file and/or stream it to a Rerun viewer.

    Parameters
    ----------
    model : mujoco.MjModel or ModelOptions, optional
        The rig whose geoms are drawn (default: ``ModelOptions()``). Only the
        geometry is used, so an ODE run can be drawn on the default rig.
    save_path : path, optional
        ``.rrd`` file to write (complete after :meth:`close`).
    live : bool, str, int or None
        ``False`` / ``None``: no live stream. ``True``: spawn a Rerun viewer (or reuse one
        already listening on port 9876) and stream to it; needs a display.
        A URL (``rerun+http://HOST:PORT/proxy``), ``"HOST:PORT"`` or a port
        number: stream to a viewer or ``rerun --serve-grpc`` already running there.
    application_id, recording_name : str
        Rerun's application id and the recording's display name (default:
        ``"method M, seed S"`` once :meth:`log_result` sees the run).
    displacement_scale : float
        Factor on z1, z2, z3 in the 3D drawing only (default
        :data:`DEFAULT_DISPLACEMENT_SCALE`; 1 is true scale).
    force_arrow_scale : float
        Length of the force arrows per newton [m/N] (default 2 mm/N).
    batch : int
        Samples buffered by :meth:`on_record` before one ``send_columns`` per entity.
    """

    def __init__(
        self,
        model=None,
        save_path: str | os.PathLike | None = None,
        live: bool | str | int = False,
        application_id: str = "onewheel_mj",
        recording_name: str | None = None,
        *,
        displacement_scale: float = DEFAULT_DISPLACEMENT_SCALE,
        force_arrow_scale: float = DEFAULT_FORCE_ARROW_SCALE,
        batch: int = DEFAULT_BATCH,
        flush_timeout: float = DEFAULT_FLUSH_TIMEOUT,
    ) -> None:
        for name, value in (("displacement_scale", displacement_scale),
                            ("force_arrow_scale", force_arrow_scale)):
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
        if not (isinstance(batch, int) and batch >= 1):
            raise ParameterError(f"batch must be an integer >= 1, got {batch!r}")
        if live is None:
            live = False
        if save_path is None and live is False:
            raise ParameterError("RerunRecorder needs a save_path, live streaming, or both")
        self.save_path = check_output_path(save_path) if save_path is not None else None
        self.drawing = RigDrawing(_to_model(model))
        self.displacement_scale = float(displacement_scale)
        self.force_arrow_scale = float(force_arrow_scale)
        self.batch = batch
        self.recording_name = recording_name
        self.live_url: str | None = None
        self._sent = 0  # rows already sent
        self._pending = 0  # rows announced by on_record
        self._series: dict | None = None
        self._last_t: float | None = None
        self._closed = False

        self.flush_timeout = float(flush_timeout)
        self._tmp_path: Path | None = None
        self.rec = rr.RecordingStream(application_id)  # neither global nor thread default
        sinks = []
        if self.save_path is not None:
            self._tmp_path = _temp_beside(self.save_path)
            sinks.append(rr.FileSink(str(self._tmp_path)))
        if live is not False:
            self.live_url = self._open_live(live)
            sinks.append(rr.GrpcSink(self.live_url))
        self.rec.set_sinks(*sinks, default_blueprint=self.blueprint())
        if recording_name:
            self.rec.send_recording_name(recording_name)
        self._log_static()

    # -- setup

    def _open_live(self, live: bool | str | int) -> str:
        if live is True:
            url = _grpc_url(True)
            if not _reachable(url):
                _require_display("spawning a Rerun viewer (--rerun-live)")
                rr.spawn(port=DEFAULT_GRPC_PORT, connect=False, hide_welcome_screen=True,
                         executable_path=rerun_executable(), recording=self.rec)
                if not _reachable(url):
                    raise RerunUnavailable(f"the spawned Rerun viewer did not listen on {url}")
            return url
        if not isinstance(live, str | int) or isinstance(live, bool):
            raise ParameterError(f"live must be True, False, a URL or a port, got {live!r}")
        url = _grpc_url(live)
        if not _reachable(url):
            raise RerunUnavailable(
                f"no Rerun viewer or server is listening at {url}: start one (`rerun`, or "
                "`rerun --serve-grpc` without a display) or use --rerun-save"
            )
        return url

    def _view_name(self) -> str:
        s = self.displacement_scale
        scale = "true scale" if s == 1 else f"displacements ×{s:g}"
        return f"Rig ({scale}; force arrows {1000 * self.force_arrow_scale:g} mm/N)"

    def blueprint(self) -> rrb.Blueprint:
        """The default layout: the 3D rig and the run's metadata beside the signal plots."""
        plots = [rrb.TimeSeriesView(origin=s.entity, name=s.label)
                 for s in SIGNALS if s.entity.startswith("signals/")]
        plots.append(rrb.TimeSeriesView(origin="road", name="road input w and estimate ŵ [m]"))
        plots.append(rrb.TimeSeriesView(origin="controller", name="fuzzy variable s [-]"))
        left = rrb.Vertical(
            rrb.Spatial3DView(
                origin="rig", name=self._view_name(),
                eye_controls=rrb.EyeControls3D(position=[0.8, -1.5, 0.8],
                                               look_target=[0.0, 0.0, 0.45], eye_up=[0, 0, 1]),
            ),
            rrb.TextDocumentView(origin=METADATA_ENTITY, name="Run"),
            row_shares=[3, 1],
        )
        return rrb.Blueprint(
            rrb.Horizontal(left, rrb.Grid(*plots, grid_columns=3), column_shares=[2, 3]),
            rrb.TimePanel(timeline=TIMELINE),
        )

    def _log_static(self) -> None:
        rec = self.rec
        rec.log("rig", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for entity, arch in self.drawing.geoms:
            rec.log(entity, arch, static=True)
        for coil in COILS:
            rec.log(coil.entity, coil.shape(), static=True)
        barrel, rod = self._cylinder()
        rec.log(BARREL_ENTITY, rr.LineStrips3D([barrel], radii=[0.02],
                                               colors=[[200, 200, 210]]), static=True)
        rec.log(ROD_ENTITY, rr.LineStrips3D([rod], radii=[0.008], colors=[[240, 240, 240]]),
                static=True)
        rec.log(FORCE_ENTITY, rr.Arrows3D.from_fields(
            radii=[0.012, 0.012], colors=[[255, 60, 40], [255, 160, 40]],
            labels=["+u on body", "-u on wheel"]), static=True)
        for s in SIGNALS:
            rec.log(s.entity, rr.SeriesLines(names=s.label, colors=[s.color], widths=1.5),
                    static=True)
        rec.log(METADATA_ENTITY, rr.TextDocument(
            "# onewheel-mj run\n\n(run in progress)\n\n" + self._drawing_note(),
            media_type=rr.MediaType.MARKDOWN), static=True)

    def _drawing_note(self) -> str:
        s = self.displacement_scale
        scale = "true scale" if s == 1 else f"×{s:g} (exaggerated for visibility)"
        note = (f"**3D drawing**: displacements {scale}; force arrows "
                f"{1000 * self.force_arrow_scale:g} mm per N, beside the body (+u) and the "
                "wheel (-u). Geometry of poles, table, wheel and body from the MJCF "
                "(illustrative, not from the paper).")
        if self.drawing.skipped:
            note += f" Not drawn (unsupported geom types): {', '.join(self.drawing.skipped)}."
        return note + "\n"

    # -- streaming

    def on_record(self, j: int, series: dict) -> None:
        """``runner.run(on_record=...)`` hook: buffer sample ``j``, send every ``batch`` samples."""
        if self._closed:
            raise RuntimeError("RerunRecorder is closed")
        if j != self._pending:
            raise ValueError(
                f"RerunRecorder records one run: expected sample {self._pending}, got {j}"
            )
        self._series = series
        self._pending = j + 1
        if self._pending - self._sent >= self.batch:
            self._send_rows(series, self._sent, self._pending)

    def flush(self) -> None:
        """Send the buffered samples now."""
        if self._series is not None and self._pending > self._sent:
            self._send_rows(self._series, self._sent, self._pending)

    def log_result(self, result) -> None:
        """Log a finished :class:`~onewheel_mj.runner.RunResult`: its series and its metadata.

        Samples already sent by :meth:`on_record` are not sent again, so a
        streamed run ends with ``log_result`` too (for the tail and the metadata).
        """
        series = result.series
        n = len(series["t"])
        if self._sent:
            if n < self._sent or series["t"][self._sent - 1] != self._last_t:
                raise ValueError("log_result got a different run than the one streamed by "
                                 "on_record; use one RerunRecorder per run")
        if n > self._sent:
            self._send_rows(series, self._sent, n)
        self._pending = max(self._pending, n)
        self.log_summary(result)

    def log_summary(self, result) -> None:
        """Log the run's metadata and RMS table as a static markdown TextDocument."""
        self.rec.log(METADATA_ENTITY, rr.TextDocument(self._summary_markdown(result),
                                                      media_type=rr.MediaType.MARKDOWN),
                     static=True)
        if self.recording_name is None:
            meta = result.meta or {}
            self.rec.send_recording_name(
                f"method {meta.get('method', '?')}, seed {meta.get('seed', '?')}")

    def _send_rows(self, series: dict, a: int, b: int) -> None:
        rows = slice(a, b)
        t = np.asarray(series["t"][rows], dtype=float)
        if not t.size:
            return
        rec, scale = self.rec, self.displacement_scale
        times = [_time_column(t)]
        for s in SIGNALS:
            values = series.get(s.key)
            if values is None:
                continue
            v = np.asarray(values[rows], dtype=float)
            finite = np.isfinite(v)
            if finite.all():
                rec.send_columns(s.entity, times, rr.Scalars.columns(scalars=v))
            elif finite.any():
                rec.send_columns(s.entity, [_time_column(t[finite])],
                                 rr.Scalars.columns(scalars=v[finite]))
        n = t.size
        for body, key in BODY_SERIES.items():
            pos = np.repeat(self.drawing.rest[body][None, :], n, axis=0)
            pos[:, 2] += scale * np.asarray(series[key][rows], dtype=float)
            rec.send_columns(f"rig/{body}", times, rr.Transform3D.columns(translation=pos))
        for coil in COILS:  # geometry logged once: only the spring's transform per sample
            lower = self.drawing.site_positions(coil.lower, series, rows, scale)
            upper = self.drawing.site_positions(coil.upper, series, rows, scale)
            stretch = np.ones((n, 3))
            stretch[:, 2] = np.maximum(upper[:, 2] - lower[:, 2], 1e-4)
            rec.send_columns(coil.entity, times,
                             rr.Transform3D.columns(translation=lower, scale=stretch))
        force = np.asarray(series["force"][rows], dtype=float) * self.force_arrow_scale
        origins = np.empty((n, 2, 3))
        origins[:, 0] = self.drawing.site_positions("body_imu", series, rows, scale)
        origins[:, 1] = self.drawing.site_positions("wheel_imu", series, rows, scale)
        origins[:, :, 0] += FORCE_SIDE_OFFSET
        vectors = np.zeros((n, 2, 3))
        vectors[:, 0, 2], vectors[:, 1, 2] = force, -force
        rec.send_columns(FORCE_ENTITY, times, rr.Arrows3D.columns(
            origins=origins.reshape(-1, 3), vectors=vectors.reshape(-1, 3)).partition([2] * n))
        self._sent = b
        self._last_t = float(series["t"][b - 1])

    def _cylinder(self) -> tuple[np.ndarray, np.ndarray]:
        """Barrel from the body end down (in the body's frame) and rod from the wheel end up
        (in the wheel's frame): two (2, 3) strips."""
        rod_site, barrel_site = CYLINDER_SITES
        d = self.drawing
        reach = CYLINDER_OVERLAP * (d.site_rest[barrel_site] - d.site_rest[rod_site])
        barrel_end = d.site_rest[barrel_site] - d.rest["body"]
        rod_end = d.site_rest[rod_site] - d.rest["wheel"]
        return (np.stack([barrel_end, barrel_end - reach]),
                np.stack([rod_end, rod_end + reach]))

    def _summary_markdown(self, result) -> str:
        meta = dict(result.meta or {})
        lines = ["# onewheel-mj run", "", "| | |", "|---|---|"]
        for key in ("method", "backend", "seed", "bandwidth", "excitation", "road_rms",
                    "settle", "duration", "timestep", "callbacks"):
            if key in meta and meta[key] is not None:
                lines.append(f"| {key} | {meta[key]} |")
        friction = meta.get("friction")
        if isinstance(friction, dict):
            text = ", ".join(f"{k} {v}" for k, v in friction.items() if v is not None)
            lines.append(f"| friction | {text} |")
        lines.append(f"| saturated samples | {result.saturated} |")
        if result.diverged:
            lines.append(f"| diverged | {result.diverged} |")
        lines.append(f"| wall time | {result.wall_time:.2f} s |")
        units = {s.key: s.label for s in SIGNALS}
        lines += ["", "## RMS over the record", "", "| signal | RMS |", "|---|---|"]
        for key in RESULT_KEYS:
            if key not in result.rms:
                continue
            label = units.get(key, "J (paper's form: 10 E[...], u in volts)")
            lines.append(f"| {label} | {result.rms[key]:.4g} |")
        return "\n".join(lines) + "\n\n" + self._drawing_note()

    # -- teardown (close and the with-block: _Published)

    def _send_last(self) -> None:
        self.flush()

    @property
    def samples_sent(self) -> int:
        """Rows of the series sent so far."""
        return self._sent


# --------------------------------------------------------------------------- studies

STUDY_SIGNALS = ("body_acc", "susp_defl", "tyre_defl", "force", "valve_voltage", "road",
                 "road_hat")


def _method_rgb(method: str) -> list[int]:
    """The method's plot colour (its registered matplotlib colour) as RGB."""
    from matplotlib.colors import to_rgb

    from onewheel_mj.controllers.registry import method_style

    color = method_style(method).color or "0.5"
    return [int(round(255 * c)) for c in to_rgb(color)]


def entity_part(name: str) -> str:
    """``name`` as one part of an entity path: characters other than letters, digits,
    ``_``, ``-`` and ``.`` (spaces, ``=``, ``:``, ``/``) become ``_`` ("mujoco coulomb 1N" ->
    ``mujoco_coulomb_1N``), so the path needs no escaping in a blueprint query."""
    part = re.sub(r"[^A-Za-z0-9_.\-]", "_", str(name))
    return part or "_"


def run_entity(group: str, method: str, seed: int) -> str:
    """The subtree of one run of a study: ``runs/<group>/<method>/seed<k>`` (group and
    method through :func:`entity_part`)."""
    return f"runs/{entity_part(group)}/{entity_part(method)}/seed{seed}"


class StudyRecorder(_Published):
    """The runs of a study (``reproduce``: each bandwidth, method and seed; ``sweep``: each
    value; ``compare``: each variant) in one recording,
    each run in its own subtree ``runs/<group>/<method>/seed<k>/signals/<signal>``, with a
    blueprint overlaying the methods' body acceleration per group (first seed), a view per
    group and method with every seed, and the study's summary as a document.

    The file is written like :class:`RerunRecorder`'s: beside the target, flushed with a
    bounded wait, verified and renamed on :meth:`close`.
    """

    def __init__(self, save_path: str | os.PathLike, study: str = "study",
                 application_id: str = "onewheel_mj", *,
                 flush_timeout: float = DEFAULT_FLUSH_TIMEOUT) -> None:
        self.save_path = check_output_path(save_path)
        self.study = study
        self.flush_timeout = float(flush_timeout)
        self._tmp_path = _temp_beside(self.save_path)
        self.rec = rr.RecordingStream(application_id)
        self.rec.set_sinks(rr.FileSink(str(self._tmp_path)))
        self.rec.send_recording_name(study)
        self.runs: dict[str, dict[str, list[int]]] = {}  # group -> method -> seeds
        self._parts: dict[str, str] = {}  # entity path part -> group
        self._closed = False

    def log_run(self, result, group: str, method: str, seed: int) -> None:
        """Log one run's signals under :func:`run_entity`."""
        base = run_entity(group, method, seed)
        part = entity_part(group)
        if self._parts.setdefault(part, group) != group:
            raise ValueError(f"study groups {self._parts[part]!r} and {group!r} would share "
                             f"the entity path runs/{part}")
        t = np.asarray(result.series["t"], dtype=float)
        color = _method_rgb(method)
        labels = {s.key: s.label for s in SIGNALS}
        for key in STUDY_SIGNALS:
            values = np.asarray(result.series.get(key, np.full(len(t), np.nan)), dtype=float)
            finite = np.isfinite(values)
            if not finite.any():
                continue
            entity = f"{base}/signals/{key}"
            self.rec.log(entity, rr.SeriesLines(names=f"{method}, seed {seed}: "
                                                f"{labels.get(key, key)}",
                                                colors=[color], widths=1.2), static=True)
            self.rec.send_columns(entity, [_time_column(t[finite])],
                                  rr.Scalars.columns(scalars=values[finite]))
        self.runs.setdefault(group, {}).setdefault(method, []).append(int(seed))

    def log_summary(self, markdown: str) -> None:
        """The study's result as a static markdown document (``study/summary``)."""
        self.rec.log("study/summary", rr.TextDocument(markdown,
                                                      media_type=rr.MediaType.MARKDOWN),
                     static=True)

    def blueprint(self) -> rrb.Blueprint:
        """Per group: body acceleration of every method's first seed overlaid, then one view
        per method with all its seeds."""
        tabs = []
        for group, methods in self.runs.items():
            first = [f"+ /{run_entity(group, m, seeds[0])}/signals/body_acc"
                     for m, seeds in methods.items()]
            overlay = rrb.TimeSeriesView(
                origin="/", contents=first,
                name=f"body acceleration z1'' [m/s²], {group}: "
                     f"{', '.join(methods)} (seed {next(iter(methods.values()))[0]})")
            per_method = [rrb.TimeSeriesView(
                origin="/", contents=[f"+ /runs/{entity_part(group)}/{entity_part(m)}"
                                      "/**/signals/body_acc"],
                name=f"{m}: body acceleration [m/s²], seeds {seeds[0]}-{seeds[-1]}")
                for m, seeds in methods.items()]
            tabs.append(rrb.Vertical(overlay, rrb.Grid(*per_method), row_shares=[2, 2],
                                     name=f"{self.study} {group}"))
        docs = rrb.TextDocumentView(origin="study/summary", name="summary")
        return rrb.Blueprint(rrb.Horizontal(rrb.Tabs(*tabs), docs, column_shares=[4, 1]),
                             rrb.TimePanel(timeline=TIMELINE))

    _warn_on_flush_failure = False  # the file's check alone reports a failed flush

    def _send_last(self) -> None:
        """The blueprint (the tabs of every run logged)."""
        if self.runs:
            self.rec.send_blueprint(self.blueprint(), make_active=True, make_default=True)
