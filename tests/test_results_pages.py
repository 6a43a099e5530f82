"""The measured numbers of the docs come from the committed result files.

``docs/hooks/results.py`` renders ``{{ NAME:PATH | FORMAT }}`` values and
``<!-- results-table: ... -->`` tables from the files of its ``FILES`` when the site is
built. Here: every placeholder of every page renders (a missing file or key fails), none
is left, a page that renders from a file names that file (and so the command that made
it), and the committed reproduce result is the run its page describes.
"""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = sorted((ROOT / "docs").glob("*.md"))


def _hook():
    spec = importlib.util.spec_from_file_location("results_hook",
                                                  ROOT / "docs" / "hooks" / "results.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


results = _hook()


def _files_used(text: str) -> set[str]:
    names = {m.group(1) for m in results.VALUE.finditer(text)}
    names |= {m.group(2) for m in results.TABLE.finditer(text)}
    names |= {m.group(3) for m in results.TABLE.finditer(text) if m.group(3) in results.FILES}
    return names - {"derived"}


def test_every_placeholder_renders_and_none_is_left():
    rendered_pages = 0
    for page in PAGES:
        text = page.read_text()
        out = results.render(text)
        if out != text:
            rendered_pages += 1
        assert not re.search(r"\{\{\s*\w+:", out), page.name
        assert "<!-- results-table" not in out, page.name
    assert rendered_pages >= 2  # reproducing.md and fit-2026-12.md at least


def test_a_page_names_the_result_files_it_renders_from():
    for page in PAGES:
        text = page.read_text()
        for name in _files_used(text):
            assert results.FILES[name] in text, f"{page.name} renders from {name} unnamed"


def test_the_results_pages_render_their_tables_from_files():
    reproduce = (ROOT / "docs" / "reproducing.md").read_text()
    assert "<!-- results-table: reproduce reproduce 5.0 -->" in reproduce
    assert "<!-- results-table: reproduce reproduce 2.5 -->" in reproduce
    fit = (ROOT / "docs" / "fit-2026-12.md").read_text()
    for table in ("fit fit 2", "fit fit 3", "fit_ratios fit fitstate", "fit_shape fit fitstate"):
        assert f"<!-- results-table: {table} -->" in fit, table
    verification = (ROOT / "docs" / "verification.md").read_text()
    assert "<!-- results-table: frontier frontier steps -->" in verification
    assert "<!-- results-table: convergence convergence steps -->" in verification
    for kind in ("sweep_dead_time ms", "sweep_natural_freq rad/s", "sweep_friction N",
                 "sweep_g_d N/m"):
        assert f"<!-- results-table: sweep {kind} -->" in reproduce, kind
    performance = (ROOT / "docs" / "performance.md").read_text()
    for table in ("bench_physics bench_physics cases", "step_cost bench_physics steps",
                  "bench_rigs bench_studies rigs"):
        assert f"<!-- results-table: {table} -->" in performance, table
    contact = (ROOT / "docs" / "contact.md").read_text()
    assert "<!-- results-table: compare compare A -->" in contact
    assert "<!-- results-table: compare_ratios compare ratios -->" in contact


def test_the_committed_reproduce_result_is_the_run_its_page_describes():
    """16 seeds, MuJoCo, RK4 at the auto step, no friction, the paper's protocol (amplitude
    kept)."""
    study = json.loads((ROOT / results.FILES["reproduce"]).read_text())
    spec = study["meta"]["spec"]
    assert study["schema"] == "onewheel-mj/reproduce"
    assert study["seeds"] == list(range(16))
    assert spec["backend"] == "mujoco" and spec["model"]["integrator"] == "RK4"
    assert spec["model"]["timestep"] == "auto"  # the default step (5/3 ms at 35 ms)
    assert spec["model"]["friction"] == {"mode": "none"}
    assert study["meta"]["amplitude"] == "kept" and set(study) >= {"5.0", "2.5"}


def test_a_rendered_table_holds_the_files_numbers():
    table = results.reproduce_table("reproduce", "5.0")
    study = results.load("reproduce")
    assert f"{study['5.0']['B']['body_acc']:.4g}" in table
    fit = results.fit_table("fit", "2")
    assert f"{results.load('fit')['tables']['2']['model']['C']['body_acc']:.4g}" in fit


def test_a_missing_key_is_an_error():
    import pytest

    with pytest.raises(ValueError, match="has no"):
        results.render("{{ fit:best/no_such_key | .3f }}")


def test_a_page_rendering_a_benchmark_says_where_it_was_measured():
    """A benchmark's file holds its ``measured_on`` (command, date, commit, load); every
    page that renders from it also renders that line."""
    for page in PAGES:
        text = page.read_text()
        for name in _files_used(text):
            if "measured_on" in results.load(name):
                assert f"<!-- results-table: measured_on {name} - -->" in text, (page.name, name)


def test_the_committed_sweeps_are_the_commands_their_page_lists():
    """Each sweep file's parameter, values and seeds are those of a `onewheel sweep` line
    of the page that renders it (values compared as numbers: exact, they are typed
    inputs); a line that names its --json names this file."""
    import shlex

    sweeps = [name for name in results.FILES if name.startswith("sweep_")]
    assert sweeps
    for name in sweeps:
        pages = [p.read_text() for p in (ROOT / "docs").glob("*.md")
                 if f"results-table: sweep {name} " in p.read_text()]
        assert pages, name
        commands = [shlex.split(line.split("#")[0]) for page in pages
                    for line in page.splitlines() if line.startswith("onewheel sweep ")]
        study = results.load(name)
        assert study["bandwidth"] == 5.0 and study["seeds"] == list(range(16)), name
        matching = [c for c in commands if c[c.index("--param") + 1] == study["param"]
                    and "--seeds" in c and c[c.index("--seeds") + 1] == "16"
                    and ("--json" not in c or c[c.index("--json") + 1]
                         == results.FILES[name])]
        assert matching, name
        words = matching[0][matching[0].index("--values") + 1:]
        values = [float(w) for w in words[:next((i for i, w in enumerate(words)
                                                 if w.startswith("--")), len(words))]]
        assert [row["value"] for row in study["rows"]] == values, name


def test_a_gzipped_result_file_is_read_transparently(tmp_path, monkeypatch):
    """A fit's state is committed gzipped (``*.state.gz``); the hook reads it as JSON."""
    import gzip

    path = tmp_path / "fit.state.gz"
    with gzip.open(path, "wt") as f:
        json.dump({"history": [{"params": {"x": 1.5}}]}, f)
    monkeypatch.setitem(results.FILES, "gz_test", str(path))  # absolute: ROOT / path is path
    results.load.cache_clear()
    try:
        assert results.render("{{ gz_test:history/0/params/x | .2f }}") == "1.50"
    finally:
        results.load.cache_clear()


# The fit pages of issue 19's rounds: what is left typed is the inputs (bounds, bandwidths,
# steps, the floor, the target, Table 1's constant) and paragraphs marked historical.
ROUND_PAGES = ("fit-2026-12-round2.md", "fit-2026-12-round3.md", "fit-2026-12-round5.md")
TYPED_INPUTS = {"0.02", "0.05", "0.3", "0.5", "0.6", "2.5", "1,000"}


def _typed_prose(text: str) -> str:
    """A page without its code, placeholders, table markers and historical paragraphs."""
    for pattern in (r"```.*?```", r"\{\{.*?\}\}", r"`[^`]*`", r"<!--.*?-->"):
        text = re.sub(pattern, "", text, flags=re.S)
    return "\n\n".join(p for p in text.split("\n\n") if "istorical*" not in p)


def test_the_fit_rounds_pages_type_no_measured_number():
    """No chi^2 value but the target's (chi^2/dof 2) and no decimal or thousands figure but
    an input is typed in the prose of the rounds' pages: the hook renders them."""
    for name in ROUND_PAGES:
        prose = _typed_prose((ROOT / "docs" / name).read_text())
        chi2 = re.findall(r"chi\^2(?:/dof)?\s*(?:of|=|is)?\s*\**\s*(\d[\d.,]*\d|\d)", prose)
        assert set(chi2) <= {"2"}, (name, chi2)
        figures = set(re.findall(r"(?<![\w.])\d[\d,]*\.\d+|(?<![\w.])\d{1,3}(?:,\d{3})+", prose))
        assert figures <= TYPED_INPUTS, (name, figures - TYPED_INPUTS)


def test_the_rounds_pages_render_their_tables_from_files():
    for name, fit, rig in (("fit-2026-12-round2.md", None, "reproduce2b"),
                           ("fit-2026-12-round3.md", "fit3c", "reproduce3c")):
        text = (ROOT / "docs" / name).read_text()
        tables = [f"fit {rig} 2", f"fit {rig} 3", f"target_check {rig} paired",
                  f"step_effect step{name[-4]}{rig[-1]} -"]
        if fit:
            tables += [f"fit {fit} 2", f"fit {fit} 3", f"target_check {fit} paired",
                       f"uncertainty {fit} -"]
        for table in tables:
            assert f"<!-- results-table: {table} -->" in text, (name, table)


def test_the_fitted_rigs_are_their_states_best_and_their_reproduce_runs_the_fits_cells():
    """A rig file of rounds two and three is the best of its state under the median sigmas
    (its chi^2 the same), and ``reproduce --rig fitted`` gave the fit's cells: the reproduce
    file's means are the rig file's (what the pages' tables render)."""
    for rig, state in (("rig2b", "state2b"), ("rig3c", "state3c")):
        best = results.load(rig)["best"]
        assert results._record(f"{state}@median:{state}")["params"] == best["params"], rig
        chi2 = results.DERIVED_OF["chi2"](rig, f"median:{state}")
        assert abs(chi2 - best["misfit"]) <= 1e-9 * best["misfit"], rig
        reproduce = results._fit_tables("reproduce" + rig[3:])
        for table, methods in best["cell_means"].items():
            for method, cells in methods.items():
                for signal in results.FIT_SIGNALS:
                    ours = reproduce[table]["model"][method][signal]
                    assert abs(ours - cells[signal]) <= 1e-9 * max(abs(ours), 1e-12), (
                        rig, table, method, signal)


def test_the_fits_tables_are_their_states_evaluations():
    """A fit's JSON holds the means of its best's evaluation in the state, and its chi^2
    is the state's under the fit's own sigmas (each candidate's in round two)."""
    for fit, sigmas in (("fit2b", "candidate"), ("fit3c", "own:fit3c"), ("fit4d", "own:fit4d")):
        tables = results._fit_tables(fit)
        for table, entry in tables.items():
            for method, cells in entry["model"].items():
                for signal in results.FIT_SIGNALS:
                    mean = results._mean(fit, table, method, signal)
                    assert abs(mean - cells[signal]) <= 1e-9 * max(abs(mean), 1e-12), fit
        misfit = results.load(fit)["best"]["misfit"]
        assert abs(results.DERIVED_OF["chi2"](fit, sigmas) - misfit) <= 1e-9 * misfit, fit


def test_which_of_the_rounds_bests_hunt():
    """Round two's own best hunts on some seeds; the rigs chosen and round three's best do
    not (the pages say so)."""
    assert results._hunts(results._record("fit2b"))
    for who in ("reproduce2b", "fit3c", "reproduce3c", "rig2b", "rig3c"):
        assert not results._hunts(results._record(who)), who


def test_the_hooks_rankings_are_the_fits_objective():
    """The hook ranks a whole state at once; on a sample of evaluations its chi^2 and its
    median and robust sigmas are :mod:`onewheel_mj.experiments.fit.objective`'s."""
    from onewheel_mj.experiments.fit import objective

    records, targets, chosen = results._history("state2b")[::25], results._targets(), \
        results._chosen()
    for sigmas in (None, results._sigmas("own:fit3c")):
        fast = results._vector_scores(records, sigmas)
        slow = [objective.misfit(r, targets, chosen, sigmas=sigmas) for r in records]
        assert all(a == b or abs(a - b) <= 1e-9 * b for a, b in zip(fast, slow, strict=True))
    for robust, reference in ((False, objective.median_sigmas(records, chosen)),
                              (True, objective.fixed_sigmas(records, targets, chosen))):
        fast = results._vector_sigmas(records, robust)
        assert all(abs(fast[c] - reference[c]) <= 1e-12 for c in chosen), robust
