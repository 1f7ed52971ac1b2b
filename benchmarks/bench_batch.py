"""Batched closed-loop simulation against one python-control simulation per scenario.

Run: ``python benchmarks/bench_batch.py`` (about two minutes on 2 cores).

A sweep of the skyhook gain on the paper's step (4 s, the paper's damper):
the anchor is :func:`mrcontrol.simulate` of the interconnected closed loop,
one scenario at a time; :func:`mrcontrol.simulate_batch` runs N scenarios in
one fixed-step RK4 integration. Printed: seconds per scenario, the speed-up
against the anchor measured in the same run, and the largest difference of
the seat-acceleration RMS between the two.
"""

import time

import numpy as np

import mrcontrol

ROAD = mrcontrol.paper_step()
DURATION = 4.0
DAMPER = mrcontrol.paper_damper()


def main():
    gains = np.linspace(1000.0, 8000.0, 256)
    anchor_gains = gains[:: len(gains) // 4][:4]
    start = time.perf_counter()
    anchor = [mrcontrol.rms(mrcontrol.simulate(
        mrcontrol.closed_loop(mrcontrol.skyhook(g), damper=DAMPER), ROAD, DURATION), "a_p")
        for g in anchor_gains]
    anchor_cost = (time.perf_counter() - start) / len(anchor_gains)
    print(f"{'method':32s} {'N':>5s} {'s/scenario':>11s} {'speed-up':>9s} {'max |dRMS|':>11s}")
    print(f"{'simulate (interconnect, RK45)':32s} {len(anchor_gains):5d} {anchor_cost:11.3f} "
          f"{1.0:9.1f} {'-':>11s}")
    for n in (1, 64, 256):
        chosen = gains[:n] if n > 4 else anchor_gains[:n]
        if n == 256:
            chosen = gains
        start = time.perf_counter()
        batch = mrcontrol.simulate_batch(mrcontrol.skyhook(), ROAD, DURATION, damper=DAMPER,
                                         block_params={"controller_c_sky": chosen})
        cost = (time.perf_counter() - start) / n
        values = batch.rms("a_p")
        index = [int(np.argmin(np.abs(chosen - g))) for g in anchor_gains
                 if np.min(np.abs(chosen - g)) == 0]
        error = max((abs(values[i] - anchor[list(anchor_gains).index(chosen[i])])
                     for i in index), default=float("nan"))
        print(f"{'simulate_batch (fused, RK4 0.5 ms)':32s} {n:5d} {cost:11.3f} "
              f"{anchor_cost / cost:9.1f} {error:11.2e}")


if __name__ == "__main__":
    main()
