"""``--rig paper|fitted FILE``: run a study on the rig a fit found (``onewheel fit``'s JSON,
or a rig file cut from it).

A fit's best parameters are spec fields (``actuator.dead_time``), controller options
(``controller.output_gain``: an option for every method that takes it) and fields of one
table only (``order@3``: applied at that table's bandwidth). A study given the fitted rig
runs it with those values; a fitted amplitude (``road_rms``) belongs to the rig, so the
studies that calibrate take it as it is where they can (reproduce, tune, montecarlo).

The fit's own settings that its misfit was computed on go with it too, where they differ
from the defaults (:data:`FIT_SETTINGS`: the spectrum's shape, the physics step and the
integrator): a Butterworth order fitted per table means nothing on the ideal band limit,
and a dead time fitted on a 2.5 ms grid is not a whole number of 1 ms steps.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

from onewheel_mj.cli.args import read_json_file
from onewheel_mj.errors import ParameterError, is_number

CONTROLLER = "controller."
# The fit's spec settings a fitted rig carries: (section, field) of the spec's JSON, by the
# spec shorthand name that sets it.
FIT_SETTINGS = {"shape": ("excitation", "shape"), "timestep": ("model", "timestep"),
                "integrator": ("model", "integrator")}


def add_rig(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rig", nargs="+", default=["paper"], metavar="paper|fitted FILE",
                   help="the paper's rig (default) or 'fitted FIT.json': the best parameters "
                        "of onewheel fit")


@dataclass(frozen=True)
class FittedRig:
    """The best parameters of a fit and the bandwidth of each of its tables."""

    path: str
    params: dict
    bandwidths: dict

    def changes(self, bandwidth: float) -> tuple[dict, dict]:
        """``(spec changes, controller options)`` at ``bandwidth``: a ``NAME@TABLE``
        parameter only where its table's bandwidth is ``bandwidth``."""
        from onewheel_mj.spec import resolve

        changes, options = {}, {}
        for name, value in self.params.items():
            field, _, table = name.partition("@")
            if table and abs(self.bandwidths.get(table, -1.0) - bandwidth) > 1e-9:
                continue
            path = resolve(field)  # a short name: observer_sign is controller.observer_sign
            if path.startswith(CONTROLLER):
                options[path[len(CONTROLLER):]] = value
            else:
                changes[field] = value
        return changes, options

    @property
    def has_amplitude(self) -> bool:
        """True if the fit set the excitation's amplitude (then no calibration)."""
        from onewheel_mj.spec import resolve

        return any(resolve(name.partition("@")[0]) == "excitation.road_rms"
                   for name in self.params)


def fitted_rig(args) -> FittedRig | None:
    """The fitted rig of ``--rig fitted FILE`` (None for ``--rig paper``), checked before
    any run."""
    rig = args.rig
    if rig[0] not in ("paper", "fitted") or len(rig) != (1 if rig[0] == "paper" else 2):
        raise ParameterError(f"--rig {' '.join(rig)}: give 'paper' or 'fitted FIT.json'")
    if rig[0] == "paper":
        return None
    path = rig[1]
    data = read_fit(path, f"--rig fitted {path!r}")
    return FittedRig(path, {**fit_settings(data.get("spec")), **data["best"]["params"]},
                     _bandwidths(data.get("tables", {}), path))


def read_fit(path: str, what: str) -> dict:
    """The JSON of ``onewheel fit`` (or a rig file cut from it) at ``path``, its best
    parameters each a number, a name or a flag; a ParameterError naming ``what``
    otherwise."""
    data = read_json_file(path, what)
    if not (isinstance(data, dict) and data.get("schema") == "onewheel-mj/fit"
            and isinstance(data.get("best"), dict)
            and isinstance(data["best"].get("params"), dict)):
        raise ParameterError(f"{what} is not the JSON of onewheel fit")
    for name, value in data["best"]["params"].items():
        if not (is_number(value) or isinstance(value, str | bool)):
            raise ParameterError(f"{what}: best parameter {name} = {value!r} "
                                 f"is not a number or a name")
    return data


def _bandwidths(tables, path: str) -> dict:
    """Each fitted table's bandwidth [Hz] (a table without one has none)."""
    if not isinstance(tables, dict):
        raise ParameterError(f"--rig fitted {path!r}: its tables are not an object")
    out = {}
    for name, table in tables.items():
        if isinstance(table, dict) and "bandwidth" in table:
            if not is_number(table["bandwidth"]):
                raise ParameterError(f"--rig fitted {path!r}: table {name}: bandwidth "
                                     f"{table['bandwidth']!r} is not a number")
            out[name] = float(table["bandwidth"])
    return out


def fit_settings(spec: dict | None) -> dict:
    """The :data:`FIT_SETTINGS` of a fit's spec (its JSON) that differ from the defaults."""
    from onewheel_mj.spec import RunSpec

    if not isinstance(spec, dict):
        return {}
    default = RunSpec().to_dict()
    out = {}
    for name, (section, field) in FIT_SETTINGS.items():
        value = spec.get(section, {}).get(field) if isinstance(spec.get(section), dict) else None
        if value is not None and value != default[section].get(field):
            out[name] = value
    return out


def apply_rig(rig: FittedRig | None, spec, options: dict, bandwidth: float):
    """``(spec, options)`` with the fitted rig's values at ``bandwidth`` (the command
    line's own ``--option`` values win over the fit's)."""
    if rig is None:
        return spec, options
    changes, fitted_options = rig.changes(bandwidth)
    try:
        spec = spec.replace(**changes) if changes else spec
    except ParameterError as exc:
        raise ParameterError(f"--rig fitted {rig.path!r}: {exc}") from None
    return spec, {**fitted_options, **options}


def rig_at_bandwidths(rig: FittedRig | None, spec, options: dict, bandwidths):
    """``(spec, options, changes_at)`` for a study over ``bandwidths``: the fitted values
    common to them on the spec and the options, the others per bandwidth. A controller
    option that differs between the bandwidths is refused (the studies take one set)."""
    if rig is None:
        return spec, options, {}
    per = {float(bw): rig.changes(float(bw)) for bw in bandwidths}
    option_sets = [o for _, o in per.values()]
    if any(o != option_sets[0] for o in option_sets):
        raise ParameterError(f"--rig fitted {rig.path!r}: a controller option fitted per "
                             f"table cannot run over several bandwidths")
    common = {k: v for k, v in per[float(bandwidths[0])][0].items()
              if all(k in c and c[k] == v for c, _ in per.values())}
    spec, options = apply_rig(FittedRig(rig.path, common, {}), spec, options, 0.0)
    changes_at = {bw: {k: v for k, v in c.items() if k not in common}
                  for bw, (c, _) in per.items()}
    return spec, {**option_sets[0], **options}, changes_at
