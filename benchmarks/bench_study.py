"""Study benchmark: in-process against 1 and 2 dask workers, and client memory.

Part 1 (speed). A study of 3 controllers (passive, skyhook, fuzzy) x ISO
8608 classes A, B, C, D x 3 speeds x 56 seeds = 2,016 scenarios of 2 s
(``--full``: 20 s; JAX engine where installed, chunks sized by cost), run
in-process, then on a ``LocalCluster`` with 1 and with 2 worker processes
(one thread each). Each is run twice: *cold* (the process or workers
compile the loops first) and *warm* (the same study again: compiled
functions reused). It prints the chunks and the spread of their estimated
costs, seconds, seconds per scenario, the speed-up of 2 workers over 1 and
whether every run's table equals the in-process one. The speed-up needs 2
free cores: on a busy machine it measures the load, not the study.

Part ``costs``. The cost of one scenario of each controller on each
engine, relative to the passive car, beside the estimate the study's
chunking uses (:data:`mrcontrol.studies.plan.RELATIVE_COSTS`).

Part 2 (memory). Metrics-only studies of 2,000 and 100,000 scenarios
(passive car, ISO C, 0.2 s scenarios, chunks of 1,024), each in a fresh
process, in-process (the client simulates too: the worst case) or, with
``--distributed``, on 2 workers; it prints the peak resident memory of that
process (``VmHWM`` of ``/proc/self/status``, Linux) and the table's size. With sizes below
100,000 (``--memory-sizes 2000 16000``) it extrapolates the peak to 100,000
scenarios from the growth between the sizes, and says so.

    python benchmarks/bench_study.py                   # parts 1 and 2 (a few minutes)
    python benchmarks/bench_study.py --part speed      # --full: 20 s scenarios
    python benchmarks/bench_study.py --part costs
    python benchmarks/bench_study.py --part memory --distributed
    python benchmarks/bench_study.py --part speed --write   # docs/_generated/bench_study.rst

``--write`` writes part 1's table, which ``docs/studies.rst`` includes.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

from doc_tables import add_write_option, command, rst_table, write

import mrcontrol
from mrcontrol.studies import run_study
from mrcontrol.studies.plan import RELATIVE_COSTS, chunk_costs, run_chunk, study_chunks
from mrcontrol.studies.run import DEFAULT_CHUNK_SIZE
from mrcontrol.studies.spec import StudySpec

SPEED_METRICS = ("rms:a_p", "rms:a_s", "rms:suspension_travel", "tyre_load_ratio")
COST_CONTROLLERS = ("passive", "constant_0A", "skyhook", "groundhook", "lqr", "fuzzy")


def speed_spec(seeds, duration=2.0, engine=None):
    """The study of part 1."""
    return StudySpec(["passive", "skyhook", "fuzzy"],
                     [{"kind": "iso8608", "class": c, "length": 500.0} for c in "ABCD"],
                     speeds=[10.0, 20.0, 30.0], seeds=seeds, duration=duration,
                     metrics=SPEED_METRICS, engine=engine)


def costs(engines=("numpy", "jax"), seeds=32, duration=1.0):
    """Time one chunk of each controller per engine (after a first, compiling run)."""
    print(f"part costs: {seeds} scenarios of {duration:g} s on ISO C per chunk, warm")
    for engine in engines:
        if engine not in mrcontrol.engine.available_engines():
            print(f"  {engine}: not installed")
            continue
        base = None
        for name in COST_CONTROLLERS:
            spec = StudySpec([name], [{"kind": "iso8608", "class": "C", "length": 200.0}],
                             speeds=[20.0], seeds=seeds, duration=duration,
                             metrics=["rms:a_p"], engine=engine)
            chunk = study_chunks(spec, seeds)[0]
            run_chunk(spec, chunk)
            start = time.perf_counter()
            run_chunk(spec, chunk)
            ms = 1e3 * (time.perf_counter() - start) / seeds
            base = base or ms
            table = RELATIVE_COSTS[engine]
            print(f"  {engine:6s} {name:12s} {ms:7.2f} ms/scenario, relative {ms / base:4.2f} "
                  f"(estimate {table.get(name, table['default']):.2f})", flush=True)


def memory_spec(scenarios):
    """A metrics-only study of about ``scenarios`` scenarios (part 2)."""
    return StudySpec(["passive"], [{"kind": "iso8608", "class": "C", "length": 100.0}],
                     speeds=[10.0, 15.0, 20.0, 25.0], seeds=max(1, scenarios // 4),
                     duration=0.2, dt=0.01, step=1e-3, metrics=["rms:a_p", "tyre_load_ratio"],
                     engine="jax")


def _timed(spec, chunk_size, client=None):
    start = time.perf_counter()
    table = run_study(spec, client=client, chunk_size=chunk_size, progress=False)
    return time.perf_counter() - start, table


def speed(seeds, chunk_size, duration):
    from distributed import Client, LocalCluster

    spec = speed_spec(seeds, duration)
    chunks = study_chunks(spec, chunk_size)
    cost = chunk_costs(spec, chunks)
    print(f"part 1: {spec!r}\n  chunks: {len(chunks)} of at most {chunk_size} scenarios, "
          f"{min(b - a for _, a, b, _ in chunks)} to {max(b - a for _, a, b, _ in chunks)} "
          f"scenarios, estimated cost {cost.min():.0f} to {cost.max():.0f}")
    rows, reference = [], None
    for workers in (None, 1, 2):
        cluster = client = None
        if workers is not None:
            start = time.perf_counter()
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=40)
            client = Client(cluster)
            print(f"  cluster of {workers} started in {time.perf_counter() - start:.1f} s")
        try:
            for run in ("cold", "warm"):
                seconds, table = _timed(spec, chunk_size, client)
                if reference is None:
                    reference = table
                same = table.equals(reference)
                name = "in-process" if workers is None else f"{workers} worker(s)"
                rows.append((name, run, seconds, len(table), same))
                print(f"  {name:12s} {run}: {seconds:7.2f} s, "
                      f"{1e3 * seconds / len(table):6.2f} ms/scenario, "
                      f"same numbers as in-process: {same}", flush=True)
        finally:
            if client is not None:
                client.close()
                cluster.close()
    times = {(r[0], r[1]): r[2] for r in rows}
    for run in ("cold", "warm"):
        print(f"  speed-up of 2 workers over 1 ({run}): "
              f"{times[('1 worker(s)', run)] / times[('2 worker(s)', run)]:.2f}x")
    return rows


def speed_table(rows):
    """Part 1's rows as a reStructuredText table, with the speed-ups of 2 workers over 1."""
    runs = {(r[0], r[1]): r for r in rows}
    table = []
    for name in dict.fromkeys(r[0] for r in rows):
        cold, warm = runs[(name, "cold")], runs[(name, "warm")]
        table.append([name, f"{cold[2]:.1f}", f"{warm[2]:.1f}",
                      f"{1e3 * warm[2] / warm[3]:.2f}",
                      "--" if name == "in-process" else ("yes" if cold[4] and warm[4] else "no")])
    ratios = [f"{run} {runs[('1 worker(s)', run)][2] / runs[('2 worker(s)', run)][2]:.2f}x"
              for run in ("cold", "warm")]
    header = ["run", "cold s", "warm s", "warm ms/scenario", "same numbers as in-process"]
    return (f"{rows[0][3]} scenarios. Speed-up of 2 workers over 1: {', '.join(ratios)}.\n\n"
            + rst_table(header, table))


def _peak_kib():
    """This process's peak resident memory (KiB): ``VmHWM`` of ``/proc/self/status``.

    Not ``getrusage``'s ``ru_maxrss``: on Linux a child started by fork and exec
    keeps its parent's at the fork, so a child of a parent that had run part 1
    reported the parent's memory, not its own.
    """
    with open("/proc/self/status") as status:
        line = next(line for line in status if line.startswith("VmHWM:"))
    return int(line.split()[1])


def _memory_child(scenarios, chunk_size, distributed):
    """Run one memory study in this (fresh) process and print JSON."""
    spec = memory_spec(scenarios)
    client = cluster = None
    if distributed:
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        client = Client(cluster)
    before = _peak_kib()
    seconds, table = _timed(spec, chunk_size, client)
    peak = _peak_kib()
    if client is not None:
        client.close()
        cluster.close()
    print(json.dumps({"scenarios": len(table), "seconds": seconds, "peak_mib": peak / 1024,
                      "before_mib": before / 1024,
                      "table_mib": table.memory_usage(deep=True).sum() / 2**20}))


def memory(sizes, chunk_size, distributed):
    where = "2 workers (client process measured)" if distributed else \
        "in-process (the client simulates)"
    print(f"part 2: metrics-only studies, {where}, chunks of {chunk_size}")
    results = []
    for size in sizes:
        command = [sys.executable, __file__, "--memory-child", str(size),
                   "--chunk-size", str(chunk_size)] + (["--distributed"] if distributed else [])
        out = subprocess.run(command, check=True, capture_output=True, text=True).stdout
        result = json.loads(out.strip().splitlines()[-1])
        results.append(result)
        print(f"  {result['scenarios']:7d} scenarios: {result['seconds']:7.1f} s, peak RSS "
              f"{result['peak_mib']:7.1f} MiB (after imports {result['before_mib']:.1f} MiB), "
              f"table {result['table_mib']:.2f} MiB", flush=True)
    if len(results) > 1 and results[-1]["scenarios"] < 100_000:
        a, b = results[0], results[-1]
        slope = (b["peak_mib"] - a["peak_mib"]) / (b["scenarios"] - a["scenarios"])
        estimate = b["peak_mib"] + slope * (100_000 - b["scenarios"])
        print(f"  extrapolated (not measured) to 100,000 scenarios: {estimate:.0f} MiB "
              f"({1024 * slope:.2f} KiB per scenario between {a['scenarios']} and "
              f"{b['scenarios']})")
    return results


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("speed", "memory", "both", "costs"), default="both")
    parser.add_argument("--seeds", type=int, default=56,
                        help="seeds of part 1 (3 x 4 x 3 x seeds scenarios)")
    parser.add_argument("--full", action="store_true",
                        help="part 1 with scenarios of 20 s instead of 2 s")
    parser.add_argument("--chunk-size", type=int, default=None)
    parser.add_argument("--memory-sizes", type=int, nargs="+", default=[2000, 100000])
    parser.add_argument("--distributed", action="store_true",
                        help="part 2 on 2 workers instead of in-process")
    parser.add_argument("--memory-child", type=int, help=argparse.SUPPRESS)
    add_write_option(parser, "bench_study.rst")
    args = parser.parse_args(argv)
    if args.memory_child is not None:
        return _memory_child(args.memory_child, args.chunk_size or 1024, args.distributed)
    print(f"mrcontrol {mrcontrol.__version__}, python {sys.version.split()[0]}")
    if args.part == "costs":
        costs()
        return 0
    if args.part in ("speed", "both"):
        rows = speed(args.seeds, args.chunk_size or DEFAULT_CHUNK_SIZE,
                     20.0 if args.full else 2.0)
        if args.write:
            write("bench_study.rst", speed_table(rows), command("bench_study.py", argv))
    if args.part in ("memory", "both"):
        memory(args.memory_sizes, args.chunk_size or 1024, args.distributed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
