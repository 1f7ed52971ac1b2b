"""Peak memory of a large batch: 10,000 scenarios of 20 s of the paper's fuzzy loop.

Each engine runs in a fresh process, which prints its peak resident memory
(``VmHWM`` of ``/proc/self/status``) before the batch (imports, JAX's runtime) and after it, the
size of the result (``outputs=``, sampled every ``dt``), and the time. The
default is one output (``a_p``) at the default ``dt`` of 1 ms, each scenario
with its own body mass and controller gain. Linux only.

    python benchmarks/engine_memory.py                    # JAX, 10,000 x 20 s
    python benchmarks/engine_memory.py --engines numpy    # about 3 minutes
    python benchmarks/engine_memory.py --n 1000 --duration 4
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

_CHILD = r"""
import json, sys, time, warnings
import numpy as np
import mrcontrol
warnings.simplefilter("ignore")
def peak_gib():       # not ru_maxrss, which a child keeps from its parent at the fork
    with open("/proc/self/status") as status:
        return int(next(l for l in status if l.startswith("VmHWM:")).split()[1]) / 2**20
engine, n, duration, outputs = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4:]
loop, road = mrcontrol.paper_closed_loop(), mrcontrol.paper_step()
params = {"plant_m_s": np.linspace(300.0, 400.0, n),
          "controller_force_scale": np.linspace(750.0, 2250.0, n)}
mrcontrol.simulate_batch(loop, road, 0.01, engine=engine, params=params, outputs=outputs)
before = peak_gib()
start = time.perf_counter()
batch = mrcontrol.simulate_batch(loop, road, duration, engine=engine, params=params,
                                 outputs=outputs)
seconds = time.perf_counter() - start
peak = peak_gib()
print(json.dumps({"before": before, "peak": peak,
                  "result": batch.y.nbytes / 2**30, "seconds": seconds}))
"""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engines", nargs="+", default=["jax"], choices=["numpy", "jax"])
    parser.add_argument("--n", type=int, default=10000)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--outputs", nargs="+", default=["a_p"])
    args = parser.parse_args(argv)
    print(f"{args.n} scenarios of {args.duration:g} s, outputs {', '.join(args.outputs)} "
          "every 1 ms (a warm-up batch of 10 ms first)")
    print(f"{'engine':8s} {'result GiB':>10s} {'peak GiB before':>16s} {'peak GiB':>9s} "
          f"{'seconds':>8s}")
    for engine in args.engines:
        out = subprocess.run([sys.executable, "-c", _CHILD, engine, str(args.n),
                              str(args.duration), *args.outputs],
                             capture_output=True, text=True, check=True)
        row = json.loads(out.stdout.splitlines()[-1])
        print(f"{engine:8s} {row['result']:10.2f} {row['before']:16.2f} {row['peak']:9.2f} "
              f"{row['seconds']:8.1f}", flush=True)


if __name__ == "__main__":
    main()
