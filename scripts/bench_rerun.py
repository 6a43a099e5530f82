"""Size and logging cost of a Rerun recording of one 12 s run: ``RerunRecorder.log_result``
of a finished run and the flush (logging), then the check of the written file (``close``'s
``rerun rrd verify`` and rename, where the recorder has them); medians of repeats in one
process.

    python scripts/bench_rerun.py [--repeats 5] [--duration 12]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from onewheel_mj.outputs import measurement_start
from onewheel_mj.rerun.recorder import RerunRecorder
from onewheel_mj.runner import run


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--duration", type=float, default=12.0)
    p.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = p.parse_args()
    measuring = measurement_start()
    result = run(method="D", duration=args.duration)
    sizes, times, closing = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            path = Path(tmp) / f"run{k}.rrd"
            start = time.perf_counter()
            rec = RerunRecorder(save_path=path)
            rec.log_result(result)
            rec.rec.flush()
            middle = time.perf_counter()
            rec.close()
            end = time.perf_counter()
            times.append(middle - start)
            closing.append(end - middle)
            sizes.append(path.stat().st_size)
    print(f"{args.duration:g} s run (method D, {len(result.series['t'])} samples): "
          f"{statistics.median(sizes) / 1e6:.3f} MB, logging {statistics.median(times):.3f} s, "
          f"close (verify, rename) {statistics.median(closing):.3f} s "
          f"(medians of {args.repeats})")
    if args.json:
        from onewheel_mj.outputs import measured_on, write_json

        write_json(args.json, {
            "measured_on": measured_on(measuring), "repeats": args.repeats,
            "duration": args.duration, "samples": len(result.series["t"]),
            "median_bytes": statistics.median(sizes), "median_logging_s": statistics.median(times),
            "median_close_s": statistics.median(closing)})


if __name__ == "__main__":
    main()
