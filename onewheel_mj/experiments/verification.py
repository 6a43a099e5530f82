"""The rig against independent references: the readings of docs/verification.md's table.

The references (the linearised 3-DOF equations' eigenvalues, scipy.signal's step response
of the valve, the 3-DOF ODE on one seeded road) and the runs compared with them live here
once: ``tests/test_physics_agreement.py`` and ``tests/test_callbacks.py`` assert their
tolerances on them, and ``scripts/verification_numbers.py`` writes what they read to
``docs/results/verification.json``, which the page renders.

The road is seed 0's 5 Hz band-limited noise at the default road RMS, un-faded, 2 s of
settling then a 10 s record; the agreement runs use the Python callbacks (the compiled
ones are the same bit for bit).
"""

from __future__ import annotations

import functools

import numpy as np

from onewheel_mj.params import RigParams

SEED = 0
SETTLE, DURATION = 2.0, 10.0
CONTROL_DT = 0.01
STEP_OPTIONS = {"voltage": 2.0, "t_on": 3.0}  # a 2 V valve step 1 s into the record
REFERENCE_GRID = 1e-4  # s: scipy's step response is read on this grid


@functools.cache
def excitation():
    """The random excitation ``onewheel_mj.run`` builds for seed 0 on the default rig,
    un-faded (shared by every agreement run)."""
    from onewheel_mj.excitation import band_limited_noise
    from onewheel_mj.runner import DEFAULT_ROAD_RMS

    return band_limited_noise(SETTLE + DURATION + CONTROL_DT, 5.0, DEFAULT_ROAD_RMS, SEED,
                              RigParams().support_stiffness, nyquist_limit=0.5 / CONTROL_DT)


def agreement_run(backend: str, method: str, timestep: float = 5e-4,
                  **model_kwargs) -> dict[str, np.ndarray]:
    """Series of one 12 s run through ``onewheel_mj.run`` on :func:`excitation`'s road;
    ``const`` is :data:`STEP_OPTIONS`' 2 V step. MuJoCo: implicitfast and the Python
    callbacks unless ``model_kwargs`` say otherwise."""
    import onewheel_mj

    if backend == "mujoco":
        model_kwargs = {"integrator": "implicitfast", "callbacks_impl": "python",
                        "timestep": timestep, **model_kwargs}
    result = onewheel_mj.run(
        method=method, backend=backend, seed=SEED, settle=SETTLE, duration=DURATION,
        excitation=excitation(), method_options=STEP_OPTIONS if method == "const" else None,
        **model_kwargs)
    if result.diverged is not None:
        raise RuntimeError(f"{backend} {method}: diverged: {result.diverged}")
    return result.series


def relative_rms_difference(series: dict, reference: dict, name: str = "body_disp") -> float:
    """RMS(series - reference) / RMS(reference) of the signal ``name``."""
    from onewheel_mj.metrics import rms

    return float(rms(series[name] - reference[name]) / rms(reference[name]))


def linear_eigenvalues(params: RigParams) -> np.ndarray:
    """Eigenvalues of docs/model.md eq. (3)-(5) with f(d) ~ k1 d (six), then of the valve
    filter (two)."""
    p = params
    k1, c, k2p, big_k = p.susp_stiffness, p.susp_damping, p.tyre_stiffness, p.support_stiffness
    mass = np.diag([p.body_mass, p.wheel_mass, p.table_mass])
    stiffness = np.array([[k1, -k1, 0.0], [-k1, k1 + k2p, -k2p], [0.0, -k2p, k2p + big_k]])
    damping = np.array([[c, -c, 0.0], [-c, c, 0.0], [0.0, 0.0, 0.0]])
    system = np.block([
        [np.zeros((3, 3)), np.eye(3)],
        [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)],
    ])
    act = p.actuator
    valve = np.roots([1.0, 2 * act.damping_ratio * act.natural_freq, act.natural_freq**2])
    return np.concatenate([np.linalg.eigvals(system), valve])


def mode_frequencies(params: RigParams) -> np.ndarray:
    """|lambda| / 2 pi of the three modes (body, wheel hop, table) [Hz], ascending."""
    return np.sort(np.abs(linear_eigenvalues(params)[:6]))[::2] / (2 * np.pi)


def linearised_eigenvalue_errors(params: RigParams, timestep: float) -> np.ndarray:
    """Relative distance of each of the MuJoCo rig's linearised eigenvalues (implicitfast
    at ``timestep``) from :func:`linear_eigenvalues`' nearest, in that order (the last two
    the valve's).

    ``mujoco.mjd_transitionFD`` (centred, eps 1e-6 m, well inside the +-1.4 mm soft zone,
    so f(d) = k1 d) gives the discrete transition matrix around rest; log(mu) / h are its
    continuous eigenvalues. mjd_transitionFD rejects actuator delays, so the model is built
    with dead time 0: the delay only shifts the input in time and changes no eigenvalue.
    """
    import mujoco
    from scipy.optimize import linear_sum_assignment

    from onewheel_mj import callbacks
    from onewheel_mj.model import build_model
    from onewheel_mj.spec import ModelSettings

    params = params.replace(**{"actuator.dead_time": 0.0})  # implicitfast: RK4 is refused
    model = build_model(rig=params, model=ModelSettings(timestep=timestep,
                                                       integrator="implicitfast"))
    data = mujoco.MjData(model)
    n = 2 * model.nv + model.na
    transition = np.zeros((n, n))
    with callbacks.installed("python"):
        mujoco.mj_forward(model, data)
        mujoco.mjd_transitionFD(model, data, 1e-6, True, transition, None, None, None)
    simulated = np.log(np.linalg.eigvals(transition).astype(complex)) / timestep
    expected = linear_eigenvalues(params)
    if not len(simulated) == len(expected) == 8:  # 3 masses x (position, velocity) + 2 valve
        raise RuntimeError(f"{len(simulated)} eigenvalues, expected {len(expected)}")
    distance = np.abs(simulated[:, None] - expected[None, :])
    rows, cols = linear_sum_assignment(distance)
    relative = np.empty(len(expected))
    relative[cols] = distance[rows, cols] / np.abs(expected[cols])
    return relative


def actuator_step_reference(t: np.ndarray, params: RigParams, voltage: float = 1.0,
                            grid: float = REFERENCE_GRID) -> np.ndarray:
    """scipy.signal's response of force_per_volt * wn^2/(s^2 + 2 zeta wn s + wn^2) to a
    ``voltage`` step at t = 0, delayed by the dead time [N].

    One ``signal.step`` on a uniform grid from 0 (exact for a constant input; scipy takes
    uniform instants only), read at the instants ``t - dead_time``, which must lie on that
    grid: 0.1 ms by default, or a physics step that divides the dead time, as the
    default ``auto`` step does; zero before the dead time.
    """
    from scipy import signal

    act = params.actuator
    wn, zeta = act.natural_freq, act.damping_ratio
    system = signal.lti([act.force_per_volt * voltage * wn**2], [1.0, 2 * zeta * wn, wn**2])
    tau = np.asarray(t, dtype=float) - act.dead_time
    index = np.rint(tau / grid).astype(int)
    if not np.allclose(index * grid, tau, atol=1e-12):
        raise ValueError(f"instants off the reference's {grid * 1e3:g} ms grid")
    _, response = signal.step(system, T=np.arange(max(int(index.max()), 1) + 1) * grid)
    return np.where(index > 0, response[np.clip(index, 0, None)], 0.0)


def actuator_step(params: RigParams, integrator: str, timestep: float,
                  duration: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """The cylinder's force [N] after every physics step of a 1 V valve step held from
    t = 0, the rig still (no road): ``(t, force)``, ``t`` the end of each step."""
    import mujoco

    from onewheel_mj import callbacks
    from onewheel_mj.backends.mujoco_rig import MujocoRig
    from onewheel_mj.excitation import zero_force
    from onewheel_mj.spec import ModelSettings

    settings = ModelSettings(integrator=integrator, timestep=timestep)
    rig = MujocoRig(zero_force(duration, params.support_stiffness), params, settings)
    model, data = rig.model, rig.data
    cylinder = model.actuator("cylinder").id
    h = model.opt.timestep
    forces = []
    with callbacks.installed("python"):
        rig.reset()
        data.ctrl[cylinder] = 1.0
        for _ in range(int(round(duration / h))):
            mujoco.mj_step(model, data)
            mujoco.mj_forward(model, data)
            forces.append(float(data.actuator_force[cylinder]))
    return (np.arange(len(forces)) + 1) * h, np.array(forces)


class RandomValve:
    """A controller that commands seeded random valve voltages, normal with standard
    deviation ``scale`` [V] (above 6 V, some beyond saturation)."""

    name = "random"
    road_estimate = float("nan")
    fuzzy_variable = float("nan")

    def __init__(self, seed: int, scale: float = 6.0) -> None:
        self.seed, self.scale = seed, scale
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def step(self, reading) -> float:
        return float(self.rng.normal(0.0, self.scale))


def spring_run(spring: str, duration: float = 10.0):
    """A run of :class:`RandomValve` (seed 11, 1 V: the deflection stays around +-a, about
    half the time outside) with the suspension spring's dead band ``spring``: ``callback``
    (k1' in the passive callback) or ``native`` (MuJoCo's tendon); compiled callbacks."""
    import onewheel_mj

    return onewheel_mj.run(RandomValve(11, 1.0), duration=duration, settle=0.5, seed=5,
                           callbacks_impl="compiled", spring=spring)


SPRING_STATES = ("body_disp", "wheel_disp", "table_disp", "susp_defl")


def mode_readings(params: RigParams) -> dict:
    """The modes' frequencies and the largest relative error of the MuJoCo rig's linearised
    eigenvalues (modes, valve) at three implicitfast steps."""
    modes = {"frequencies_hz": [float(f) for f in mode_frequencies(params)],
             "max_relative_eigenvalue_error": {}, "max_relative_valve_eigenvalue_error": {}}
    for h in (5e-4, 2.5e-4, 1e-4):
        relative = linearised_eigenvalue_errors(params, h)
        modes["max_relative_eigenvalue_error"][f"{h:g}"] = float(relative[:6].max())
        modes["max_relative_valve_eigenvalue_error"][f"{h:g}"] = float(relative[6:].max())
    return modes


def actuator_readings(params: RigParams) -> dict:
    """The 1 V step's largest force error against :func:`actuator_step_reference` [N] and
    the last instant the force is exactly zero [s], implicitfast at 0.5 ms and RK4 at 1 ms."""
    actuator = {"dead_time": params.actuator.dead_time}
    for integrator, h in (("implicitfast", 5e-4), ("RK4", 1e-3)):
        t, force = actuator_step(params, integrator, h)
        actuator[f"{integrator} {h:g}"] = {
            "max_error_N": float(np.max(np.abs(force - actuator_step_reference(t, params)))),
            "last_zero_s": float(t[np.flatnonzero(force != 0.0)[0] - 1]),
        }
    return actuator


SIGNALS = ("body_acc", "body_vel", "body_disp", "susp_defl", "tyre_defl")


def ode_readings(params: RigParams, run=agreement_run) -> dict:
    """Against the 3-DOF ODE: the 2 V step's error in z1 (RK4 0.5 ms, implicitfast 0.5 and
    0.25 ms), the velocity sensors' error (passive, implicitfast 0.5 ms), and the 2-DOF
    ODE's change of each RMS and its series' difference (passive and 2 V step). ``run`` is
    :func:`agreement_run` or a cache of it; the road is the default rig's."""
    from onewheel_mj.metrics import rms

    if params != RigParams():
        raise ValueError("the agreement runs are of the default rig")
    ode = {m: run("ode", m) for m in ("A", "const")}
    step = {f"{integrator} {h:g}": relative_rms_difference(
        run("mujoco", "const", h, integrator=integrator), ode["const"])
        for integrator, h in (("RK4", 5e-4), ("implicitfast", 5e-4), ("implicitfast", 2.5e-4))}
    passive = run("mujoco", "A", 5e-4)
    sensors = {name: relative_rms_difference(passive, ode["A"], name)
               for name in ("body_vel", "wheel_vel")}
    reduced = {}
    for method in ("A", "const"):
        two = run("ode2", method)
        reduced[method] = {
            "rms_change": {s: float(rms(two[s]) / rms(ode[method][s]) - 1.0) for s in SIGNALS},
            "series_difference": {s: relative_rms_difference(two, ode[method], s)
                                  for s in SIGNALS}}
    return {"step_2v": step, "velocity_sensors_implicitfast_0.0005": sensors,
            "reduced_2dof": reduced}


def dead_band_readings(params: RigParams) -> dict:
    """The largest difference of any state between :func:`spring_run`'s two springs [m]."""
    if params != RigParams():
        raise ValueError("the spring runs are of the default rig")
    callback, native = spring_run("callback"), spring_run("native")
    return {"max_state_difference_m": float(max(
        np.max(np.abs(callback.series[k] - native.series[k])) for k in SPRING_STATES))}


SECTIONS = {"modes": mode_readings, "actuator_step": actuator_readings, "ode": ode_readings,
            "spring_dead_band": dead_band_readings}


def readings(params: RigParams | None = None) -> dict:
    """Every reading of docs/verification.md's table that no other result file holds, by
    section of :data:`SECTIONS`, computed as the tests compute them (about 10 s)."""
    params = RigParams() if params is None else params
    return {name: section(params) for name, section in SECTIONS.items()}
