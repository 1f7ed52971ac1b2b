"""Where the numpy engine's time goes: the figures quoted in docs/engine.rst and docs/damper.rst.

Prints, for the paper's fuzzy loop,

* the time of one evaluation of the loop (all its blocks, once) at N = 1,
  which is Python's work between numpy calls, and at N = 10,000;
* the minor page faults per RK4 step of a 0.2 s batch of 10,000 scenarios in
  a fresh process, with the engine's allocator primer (``run_numpy``) and
  without it;

and the cost of the branch weight's ``tanh`` form against the logistic form
that :meth:`mrcontrol.damper.AccelerationBranch.upper_weight` computes, on
10,000 points. Linux only (page faults from ``resource.getrusage``).

    python benchmarks/numpy_costs.py
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

import mrcontrol
from mrcontrol.engine import backends
from mrcontrol.engine.core import make_functions
from mrcontrol.engine.graph import system_graph

_FAULTS = r"""
import resource, sys, warnings
import numpy as np
import mrcontrol
import mrcontrol.engine.backends as backends
warnings.simplefilter("ignore")
backends._primed = sys.argv[1] == "without"      # marks the primer as done: skipped
n = 10000
rng = np.random.default_rng(0)
params = {"plant_m_s": rng.uniform(300, 400, n),
          "controller_force_scale": 1500 * rng.uniform(0.5, 1.5, n)}
loop, road = mrcontrol.paper_closed_loop(), mrcontrol.paper_step()
mrcontrol.simulate_batch(loop, road, 0.02, engine="numpy", params=params, outputs=["a_p"])
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
mrcontrol.simulate_batch(loop, road, 0.2, engine="numpy", params=params,
                         outputs=["a_p", "a_s", "x_p", "seat_travel"])
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 200)
"""


def _best(function, repeat=7, number=20):
    function()
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function()
        best = min(best, (time.perf_counter() - start) / number)
    return best


def main():
    backends._prime_allocator()             # as run_numpy does before its first run
    graph = system_graph(mrcontrol.paper_closed_loop())
    derivative, _, _ = make_functions(graph, np)
    for n in (1, 10000):
        rng = np.random.default_rng(0)
        params = dict(graph.params())
        params["plant_m_s"] = rng.uniform(300, 400, n)
        params["controller_force_scale"] = 1500 * rng.uniform(0.5, 1.5, n)
        x = 0.01 * rng.normal(size=(graph.nstates, n))
        u = [np.full(1, 0.05)]
        seconds = _best(lambda x=x, u=u, params=params: derivative(0.0, x, u, params))
        print(f"one evaluation of the paper's fuzzy loop, N = {n:5d}: {1e6 * seconds:7.0f} us")
    for mode in ("with", "without"):
        out = subprocess.run([sys.executable, "-c", _FAULTS, mode], capture_output=True,
                             text=True, check=True)
        print(f"minor page faults per RK4 step, N = 10,000, {mode:7s} the allocator primer: "
              f"{float(out.stdout.split()[-1]):5.0f}")
    branch = mrcontrol.damper.AccelerationBranch()
    z, v = 1e-3 * np.random.default_rng(1).normal(size=10000), np.zeros(10000)
    tanh = _best(lambda: 0.5 * (1.0 - np.tanh(branch.acceleration(z, v) / branch.a_eps)),
                 number=200)
    logistic = _best(lambda: branch.upper_weight(z, v), number=200)
    tanh_alone = _best(lambda: np.tanh(z), number=200)
    exp_alone = _best(lambda: np.exp(z), number=200)
    print(f"branch weight on 10,000 points: tanh form {1e6 * tanh:.0f} us, logistic form "
          f"{1e6 * logistic:.0f} us (np.tanh alone {1e6 * tanh_alone:.0f} us, np.exp alone "
          f"{1e6 * exp_alone:.0f} us)")


if __name__ == "__main__":
    main()
