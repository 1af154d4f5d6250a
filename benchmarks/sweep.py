"""The speed-up of a study on a local Dask cluster with 1 and 2 worker processes against the
same runs serially in this process, and the per-task overhead of Dask.

    python benchmarks/sweep.py [--runs N] [--stop S] [--repeats R]

A study of N charge values of the reference spinner (S seconds at 0.5 s each run). The
clusters are started once (their start-up is reported apart) and the modes interleaved R
times; the ratios are of the same repeat, and the ranges across repeats are printed (the
machine is shared: single timings are noise). The per-task overhead is measured with runs
of one step, where the run itself costs next to nothing: (Dask time - serial time) / tasks.
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import time

from lorentz_fmu.study import Study, parse_vary, plan


def _timed(study: Study, points, **kw) -> tuple[float, float]:
    """The study's wall time [s] and the part of it spent outside the runs themselves, per
    run [s] (scheduling, shipping, collecting: what the rows' own wall_s do not hold)."""
    started = time.perf_counter()
    rows = study.run(points, **kw)
    elapsed = time.perf_counter() - started
    bad = [r["status"] for r in rows if r["status"] != "ok"]
    assert not bad, bad
    workers = kw.get("workers_in_cluster", 1)
    return elapsed, (elapsed * workers - sum(r["wall_s"] for r in rows)) / len(rows)


def _ratios(a: list[float], b: list[float]) -> str:
    return _span([x / y for x, y in zip(a, b, strict=True)])


def _span(values: list[float], fmt: str = ".2f") -> str:
    return f"{min(values):{fmt}} to {max(values):{fmt}}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=8, help="runs in the study (default 8)")
    ap.add_argument("--stop", type=float, default=300.0, help="s of each run (default 300)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--tiny", type=int, default=40, help="one-step runs for the overhead (default 40)")
    args = ap.parse_args()
    from dask.distributed import LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)  # the clusters' closing words

    with tempfile.TemporaryDirectory() as build:
        study = Study.from_scenario(
            "examples/reference_spinner.toml", stop_time=args.stop, step_size=0.5, build_dir=build
        )
        tiny_study = Study.from_scenario(
            "examples/reference_spinner.toml", stop_time=0.5, step_size=0.5, build_dir=build
        )
        points = plan([parse_vary(f"torque.Q=logspace:-6:1:{args.runs}")])
        tiny = plan([parse_vary(f"torque.Q=logspace:-6:1:{args.tiny}")])
        clusters, startup = {}, {}
        for n in (1, 2):
            t = time.perf_counter()
            clusters[n] = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                silence_logs=logging.ERROR,
            )
            startup[n] = time.perf_counter() - t
        try:
            serial, one, two, overhead, floor = [], [], [], [], []
            for _ in range(args.repeats):
                serial.append(_timed(study, points, executor="serial")[0])
                one.append(_timed(study, points, executor="dask", scheduler=clusters[1].scheduler_address)[0])
                two.append(_timed(study, points, executor="dask", scheduler=clusters[2].scheduler_address)[0])
                floor.append(_timed(tiny_study, tiny, executor="serial")[1])
                overhead.append(
                    _timed(tiny_study, tiny, executor="dask", scheduler=clusters[1].scheduler_address)[1]
                )
        finally:
            for c in clusters.values():
                c.close()
    ms = [1e3 * o for o in overhead]
    print(f"study: {args.runs} runs of {args.stop:g} s at 0.5 s (reference spinner), {args.repeats} repeats")
    print(f"  serial, this process: {_span(serial)} s")
    print(f"  Dask, 1 worker:       {_span(one)} s; serial / 1 worker: {_ratios(serial, one)}")
    print(f"  Dask, 2 workers:      {_span(two)} s; serial / 2 workers: {_ratios(serial, two)}")
    print(f"  speed-up 1 -> 2 workers: {_ratios(one, two)}")
    print(f"  per-task overhead on 1 worker ({args.tiny} one-step runs): {_span(ms, '.1f')} ms")
    print(f"    (serially, outside the runs: {_span([1e3 * f for f in floor], '.2f')} ms per run)")
    print(
        f"  LocalCluster start-up, once per study: 1 worker {startup[1]:.1f} s, 2 workers {startup[2]:.1f} s"
    )


if __name__ == "__main__":
    main()
