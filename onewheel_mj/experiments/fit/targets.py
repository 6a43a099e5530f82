"""Target tables: the measured RMS tables a fit matches (the paper's Tables 2 and 3 by
default, or a user's own rig's from a file).

A target table has a name ("2"), the excitation bandwidth it was measured at [Hz] and cells
``{method: {signal: value}}`` with the signal keys of ``reproduce`` (``body_acc``,
``body_vel``, ``body_disp``, ``susp_defl``, ``tyre_defl``, ``force``, ``J``), SI units.

File forms (both written by hand or by a script)::

    JSON  {"tables": {"2": {"bandwidth": 5.0, "cells": {"A": {"body_acc": 0.8732, ...}}}}}
    CSV   table,bandwidth,method,signal,value      (a header line, then one cell per line)
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

from onewheel_mj.errors import ParameterError, is_number
from onewheel_mj.metrics import RESULT_KEYS
from onewheel_mj.paper import TABLES


@dataclass(frozen=True)
class TargetTable:
    """One measured table: ``name``, ``bandwidth`` [Hz], ``cells[method][signal]``."""

    name: str
    bandwidth: float
    cells: dict

    @property
    def methods(self) -> list[str]:
        return list(self.cells)


def paper_targets() -> dict[str, TargetTable]:
    """The paper's Tables 2 (5 Hz) and 3 (2.5 Hz)."""
    return {name: TargetTable(name, bw, {m: dict(c) for m, c in cells.items()})
            for name, (bw, cells) in TABLES.items()}


def _check_cells(tables: dict[str, TargetTable], where: str) -> dict[str, TargetTable]:
    from onewheel_mj.controllers import METHODS
    from onewheel_mj.experiments.reproduce import check_bandwidths

    if not tables:
        raise ParameterError(f"{where}: no tables")
    for table in tables.values():
        try:
            check_bandwidths([table.bandwidth], "bandwidth")
        except ParameterError as exc:
            raise ParameterError(f"{where}: table {table.name}: {exc}") from None
        if "A" not in table.cells:
            raise ParameterError(f"{where}: table {table.name} has no method A (passive)")
        for method, cells in table.cells.items():
            if method not in METHODS:
                raise ParameterError(f"{where}: table {table.name}: unknown method "
                                     f"{method!r}")
            for signal, value in cells.items():
                if signal not in RESULT_KEYS:
                    raise ParameterError(f"{where}: table {table.name}, {method}: unknown "
                                         f"signal {signal!r}; known: {', '.join(RESULT_KEYS)}")
                if not (is_number(value) and value >= 0):  # JSON true is not 1
                    raise ParameterError(f"{where}: table {table.name}, {method} {signal}: "
                                         f"{value!r} is not a number >= 0")
    return tables


def load_targets(path: str | Path) -> dict[str, TargetTable]:
    """The target tables of a JSON or CSV file (by its suffix); checked, or a
    ParameterError naming the file and the bad value."""
    path = Path(path)
    where = f"--targets {str(path)!r}"
    try:
        text = path.read_text(encoding="utf-8-sig")  # a byte-order mark (Excel's) is not data
    except OSError as exc:
        raise ParameterError(f"{where}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(f"{where} is not UTF-8 text") from None
    if path.suffix.lower() == ".csv":
        return _check_cells(_from_csv(text, where), where)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ParameterError(f"{where} is not JSON: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("tables"), dict):
        raise ParameterError(f'{where}: expected {{"tables": {{NAME: {{"bandwidth": HZ, '
                             f'"cells": {{...}}}}}}}}')
    tables = {}
    for name, table in data["tables"].items():
        if not isinstance(table, dict) or set(table) != {"bandwidth", "cells"}:
            raise ParameterError(f'{where}: table {name} must have exactly "bandwidth" and '
                                 f'"cells"')
        cells = table["cells"]
        if not isinstance(cells, dict) or not all(isinstance(c, dict) for c in cells.values()):
            raise ParameterError(f"{where}: table {name}: cells must be {{method: {{signal: "
                                 f"value}}}}")
        if not is_number(table["bandwidth"]):
            raise ParameterError(f"{where}: table {name}: bandwidth {table['bandwidth']!r} is "
                                 f"not a number")
        tables[str(name)] = TargetTable(str(name), float(table["bandwidth"]),
                                        {m: dict(c) for m, c in cells.items()})
    return _check_cells(tables, where)


def _from_csv(text: str, where: str) -> dict[str, TargetTable]:
    rows = list(csv.DictReader(text.splitlines()))
    columns = ["table", "bandwidth", "method", "signal", "value"]
    if not rows or list(rows[0]) != columns:
        raise ParameterError(f"{where}: expected the header {','.join(columns)}")
    bandwidths: dict[str, float] = {}
    cells: dict[str, dict] = {}
    for line, row in enumerate(rows, start=2):
        try:
            bandwidth, value = float(row["bandwidth"]), float(row["value"])
        except (TypeError, ValueError):
            raise ParameterError(f"{where}, line {line}: bandwidth and value must be "
                                 f"numbers") from None
        name = row["table"].strip()
        if bandwidths.setdefault(name, bandwidth) != bandwidth:
            raise ParameterError(f"{where}, line {line}: table {name} has two bandwidths")
        method_cells = cells.setdefault(name, {}).setdefault(row["method"].strip(), {})
        signal = row["signal"].strip()
        if signal in method_cells:
            raise ParameterError(f"{where}, line {line}: {name} {row['method']} {signal} is "
                                 f"given twice")
        method_cells[signal] = value
    return {name: TargetTable(name, bandwidths[name], cells[name]) for name in cells}


def targets_to_dict(tables: dict[str, TargetTable]) -> dict:
    """The JSON file form of :func:`load_targets`."""
    return {"tables": {t.name: {"bandwidth": t.bandwidth, "cells": t.cells}
                       for t in tables.values()}}
