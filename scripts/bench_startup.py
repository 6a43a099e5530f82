"""Start-up time of the ``onewheel`` command with and without numba's cache of the compiled
callbacks (``~/.cache/onewheel-mj/numba``, see onewheel_mj/callbacks/compiled.py).

Each repeat runs ``onewheel run`` on a flat road for one 10 ms sample (nearly all of it is
start-up) twice, interleaved: with a warm cache, and with an empty cache directory
(``NUMBA_CACHE_DIR`` set to a fresh temporary directory, so numba compiles). Prints the
medians and their ratio. Not a test: run it by hand, ``python scripts/bench_startup.py``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

from onewheel_mj.outputs import measurement_start

# A flat road (no random road's FFT), one 10 ms sample: nearly all of it is start-up.
COMMAND = [sys.executable, "-m", "onewheel_mj.cli", "run", "--road", "step", "--road-height",
           "0", "--duration", "0.01", "--settle", "0"]


def once(env: dict) -> float:
    start = time.perf_counter()
    subprocess.run(COMMAND, env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", metavar="PATH", help="also write the times as JSON")
    args = parser.parse_args()
    measuring = measurement_start()
    base = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    once(base)  # make sure the user cache is warm
    warm, cold = [], []
    for _ in range(args.repeats):
        warm.append(once(base))
        with tempfile.TemporaryDirectory() as empty:
            cold.append(once({**base, "NUMBA_CACHE_DIR": empty}))
    w, c = statistics.median(warm), statistics.median(cold)
    print(f"onewheel run (one sample), medians of {args.repeats} interleaved repeats:")
    print(f"  warm cache  {w:.2f} s   ({', '.join(f'{x:.2f}' for x in warm)})")
    print(f"  no cache    {c:.2f} s   ({', '.join(f'{x:.2f}' for x in cold)})")
    print(f"  ratio       {c / w:.2f}x")
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {"measured_on": measured_on(measuring), "repeats": args.repeats,
                               "warm_s": warm, "no_cache_s": cold, "median_warm_s": w,
                               "median_no_cache_s": c, "ratio": c / w})


if __name__ == "__main__":
    main()
