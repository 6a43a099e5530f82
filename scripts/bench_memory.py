"""The peak resident memory of a montecarlo study, by its run count (issue 22's bound).

    python scripts/bench_memory.py --samples 250 500 --json docs/results/bench-memory.json

Runs ``onewheel montecarlo --method B --vary body_mass=+-10% --samples N --seeds 4
--jobs 1`` in a fresh process for each N (4 N runs, plus the calibration's) and records
the child's peak resident set size (``getrusage(RUSAGE_CHILDREN).ru_maxrss``, kibibytes on
Linux), one child at a time so that each peak is that child's own. Written atomically
with where it was measured.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

from onewheel_mj.outputs import measured_on, measurement_start, write_json

SEEDS = 4


def peak_mb(samples: int) -> tuple[float, float]:
    """(peak resident MB, wall seconds) of one montecarlo of ``samples`` rigs."""
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "onewheel_mj.cli", "montecarlo", "--method", "B",
                   "--vary", "body_mass=+-10%", "--samples", str(samples), "--seeds",
                   str(SEEDS), "--jobs", "1", "--quiet", "--json", os.path.join(tmp, "mc.json")]
        start = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=tmp)
        wall = time.perf_counter() - start
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0, wall


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--samples", type=int, nargs="+", default=[250])
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args()
    measuring = measurement_start()
    rows = []
    for samples in args.samples:  # one child at a time: RUSAGE_CHILDREN is the largest so far
        mb, wall = peak_mb(samples)
        rows.append({"samples": samples, "runs": samples * SEEDS, "peak_rss_mb": mb,
                     "wall_s": wall})
        print(f"{samples * SEEDS} runs: peak resident {mb:.0f} MB, {wall:.0f} s")
    if args.json:
        write_json(args.json, {"measured_on": measured_on(measuring), "seeds": SEEDS,
                               "studies": rows})


if __name__ == "__main__":
    main()
