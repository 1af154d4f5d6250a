"""The `lorentz-fmu` command: build the units, run a scenario."""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path

from .native_build import NativeBuildError


def _cmd_build(args: argparse.Namespace) -> int:
    if args.native:
        from .native_build import build_native

        paths = build_native(args.out or Path("build") / "native")
    else:
        from .build import build_all

        paths = build_all(args.out or "build")
    for path in paths:
        print(path)
    return 0


class _Progress:
    """A progress bar on stderr, shown only once a run has taken more than a second."""

    def __init__(self, label: str, what: str = "steps"):
        self.label, self.start, self.last, self.shown = label, time.perf_counter(), 0.0, False
        self.tty, self.what = sys.stderr.isatty(), what
        self.k0: int | None = None

    def __call__(self, k: int, n: int, failed: int | None = None) -> None:
        now = time.perf_counter()
        k0 = self.k0 = k if self.k0 is None else self.k0  # what was done before (a resumed study)
        if now - self.start < 1.0 or (now - self.last < (0.2 if self.tty else 5.0) and k < n):
            return
        self.last, self.shown = now, True
        frac, rate = k / n, (k - k0) / (now - self.start)
        bar = "#" * int(30 * frac)
        eta = f"{(n - k) / rate:.0f} s left" if rate > 0 else "time left unknown"
        more = f", {failed} failed" if failed else ""
        line = f"{self.label} [{bar:<30}] {100 * frac:5.1f}% {k}/{n} {self.what}{more}, {eta}"
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.shown and self.tty:
            print(file=sys.stderr)


class _Stopped(BaseException):
    """SIGINT or SIGTERM outside the run (while loading or building); no unit is loaded then."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _Stops:
    """SIGINT and SIGTERM outside the run: raised at once as :class:`_Stopped` and also
    recorded, because a raise that lands in a finalizer (a TemporaryDirectory's, a zip
    file's) is swallowed by the interpreter; :meth:`check` between phases catches those."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.signum = 0
        self.after = ""  # once the files are written: what the stop message says of them

    def __call__(self, signum: int, frame) -> None:
        self.signum = self.signum or signum
        raise _Stopped(signum)

    def check(self) -> None:
        if self.signum:
            raise _Stopped(self.signum)


_STOPS = _Stops()


def _signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _check_output(path: Path, option: str) -> None:
    """Refuse, before the run, a place where the result could not be written; creates nothing."""
    from .scenario import ScenarioError

    if path.is_dir():
        raise ScenarioError(f"{option} {path}: is a folder")
    if not path.parent.is_dir():
        raise ScenarioError(f"{option} {path}: the folder {path.parent} does not exist")
    try:
        created = not path.exists()
        flags = os.O_WRONLY | (os.O_CREAT | os.O_EXCL if created else os.O_APPEND | os.O_NONBLOCK)
        fd = os.open(path, flags, 0o644)
        try:
            os.write(fd, b"")  # a device that takes nothing (/dev/full) says so now
        finally:
            os.close(fd)
            if created:
                os.unlink(path)
    except OSError as exc:
        if exc.errno == errno.ENXIO:  # a FIFO whose reader is not there yet
            return
        raise ScenarioError(f"{option} {path}: cannot write there: {exc.strerror}") from None


def _check_plot_format(path: Path) -> None:
    from matplotlib.backend_bases import FigureCanvasBase

    from .scenario import ScenarioError

    kinds = sorted(FigureCanvasBase.get_supported_filetypes())
    if path.suffix[1:].lower() not in kinds:
        raise ScenarioError(
            f"--plot {path}: matplotlib cannot write a {path.suffix or 'suffix-less'} file "
            f"(it writes .{', .'.join(kinds)})"
        )


def _cmd_simulate(args: argparse.Namespace) -> int:
    from .api import open_scenario

    sc = None
    try:
        overrides = dict(_split_ssv(text) for text in args.ssv)
        # an .ssp's FMUs are in a folder that goes with the scenario
        sc = open_scenario(args.scenario, build_dir=args.build_dir, ssv=overrides)
        _STOPS.check()
        return _simulate(args, sc)
    finally:
        if sc is not None and sc.resources is not None:
            sc.resources.cleanup()


def _simulate(args: argparse.Namespace, sc) -> int:
    from fmpy.util import write_csv

    from . import scenario as scn
    from .api import prepare_scenario, simulate_scenario
    from .cosim import CoSimulationError, InterruptedRunError, SignalLatch
    from .derived import finish
    from .plot import plot_columns, plot_coupled

    scn.apply_overrides(sc, args.stop, args.step, args.set, args.output_interval)
    if args.scheme:
        sc.scheme = args.scheme
    # The units this project builds come from its present sources: missing or stale, rebuild.
    built = prepare_scenario(sc, build_dir=args.build_dir, native=args.native)
    for what in built:
        print(f"built the {what} from the installed sources", file=sys.stderr)
    _STOPS.check()
    kinds = {n: Path(p).stem for n, p in sc.units.items()}
    # ChargedSpacecraft is both: the torque and the attitude outputs of one instance
    torque = next((n for n, k in kinds.items() if k in ("LorentzTorque", "ChargedSpacecraft")), None)
    attitude = next((n for n, k in kinds.items() if k in ("RigidBodyAttitude", "ChargedSpacecraft")), None)
    # The CSV's columns: --output's exactly; else the file's outputs (default: every connected
    # output) with the derived spin-axis columns of every instance whose H and W are recorded.
    columns = list(args.output) if args.output else None
    if args.output:
        sc.outputs, sc.keys["outputs"] = list(args.output), "--output"
    elif not sc.outputs:
        sc.outputs = list(dict.fromkeys(c.source for c in sc.connections))
    if args.plot:
        if torque is None or attitude is None:
            raise scn.ScenarioError(
                "--plot draws a LorentzTorque-RigidBodyAttitude pair or a ChargedSpacecraft; "
                "this scenario has none"
            )
        sc.outputs += [c for c in plot_columns(torque, attitude) if c not in sc.outputs]
    scn.validate(sc)
    from .cosim.engines.native import choose_engine

    try:  # before the run: a pythonfmu unit under --engine native is a bad request
        engine = choose_engine(args.engine, sc.units)
    except ValueError as exc:
        raise scn.ScenarioError(f"--engine {args.engine}: {exc}") from None
    out = Path(args.out) if args.out else Path(f"{Path(args.scenario).stem}.csv")
    _check_output(out, "--out")
    if args.plot:
        _check_plot_format(Path(args.plot))
        _check_output(Path(args.plot), "--plot")
    _STOPS.check()
    progress = _Progress(Path(args.scenario).stem)
    started = time.perf_counter()
    # From here to the files written, SIGINT and SIGTERM only set latch.signum: the run stops
    # at the next step boundary and what it has is written.
    with SignalLatch((signal.SIGINT, signal.SIGTERM)) as latch:
        try:
            result = simulate_scenario(sc, progress=progress, interrupt=latch, engine=engine)
        except CoSimulationError as exc:
            progress.close()
            write_csv(str(out), finish(exc.result, columns))
            n = len(exc.result)
            if isinstance(exc, InterruptedRunError):
                print(f"lorentz-fmu simulate: {exc}; the {n} rows recorded are in {out}", file=sys.stderr)
                return 128 + exc.signum
            print(
                f"lorentz-fmu simulate: {exc}; the {n} rows recorded before the failure are in {out}",
                file=sys.stderr,
            )
            return 1
        progress.close()
        elapsed = time.perf_counter() - started
        write_csv(str(out), finish(result, columns))
        n = _steps(sc, result)
        every = sc.output_every()
        rows = f", a row every {every} steps ({len(result)} rows)" if every > 1 else ""
        print(
            f"{n} steps of {sc.step:g} s to t = {result['time'][-1]:g} s in {elapsed:.1f} s "
            f"({n / elapsed:.0f} steps/s), {sc.frame} frame, {sc.algorithm}, scheme {sc.scheme}{rows}; "
            f"wrote {out}"
        )
        if args.plot:
            q = sc.parameters.get(torque, {}).get("Q", "default")
            coupled = f", {sc.frame}-frame torque" if torque != attitude else ""
            rows = f", a row every {every} steps" if every > 1 else ""
            title = f"{Path(args.scenario).stem}: Q = {q} C, step {sc.step:g} s{coupled}{rows}"
            plot_coupled(result, args.plot, torque, attitude, title=title)
            print(f"wrote {args.plot}")
    _STOPS.after = f"after the run; all {len(result)} rows are in {out}"
    if latch.signum:  # arrived after the last step: everything is written
        raise _Stopped(latch.signum)
    _STOPS.check()
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .cosim import InterruptedRunError, SignalLatch
    from .study import Study, StudyError, choose_executor, dask_available, parse_vary, plan, plot_study

    axes = [parse_vary(v) for v in args.vary]
    points = plan(axes, args.samples, args.seed)
    workers = args.workers or ((os.cpu_count() or 1) if dask_available() else 1)
    out = Path(args.out) if args.out else Path(f"{Path(args.scenario).stem}_study.csv")
    if args.plot:
        _check_plot_format(Path(args.plot))
        _check_output(Path(args.plot), "--plot")
    study = Study.from_scenario(
        args.scenario,
        stop_time=args.stop,
        step_size=args.step,
        sets=args.set,
        native=args.native,
        engine=args.engine,
        scheme=args.scheme,
        output_interval=args.output_interval,
        build_dir=args.build_dir,
    )
    _STOPS.check()
    serial = choose_executor("auto", workers, args.scheduler) == "serial"
    where = (
        f"the cluster at {args.scheduler}"
        if args.scheduler
        else "this process (serially)"
        if serial
        else f"a local Dask cluster of {workers} worker(s)"
    )
    progress = _Progress(f"sweep {Path(args.scenario).stem}", "runs")
    _STOPS.after = f"with the finished runs in {out}; the same command resumes the study"
    started = time.perf_counter()
    # A serial study runs in this process: a signal stops its run at a step boundary. Under
    # Dask a signal raises here at once and the cluster is closed on the way out.
    with SignalLatch((signal.SIGINT, signal.SIGTERM)) if serial else _no_latch() as latch:
        try:
            rows = study.run(
                points, out, workers=workers, scheduler=args.scheduler, progress=progress, interrupt=latch
            )
        except InterruptedRunError as exc:
            raise _Stopped(exc.signum) from None
        finally:
            progress.close()
    if latch is not None and latch.signum:
        raise _Stopped(latch.signum)
    if len(rows) != len(points):  # pragma: no cover - only an interrupt leaves a study short
        raise StudyError(f"the study stopped after {len(rows)} of {len(points)} runs")
    failed = sum(r["status"] != "ok" for r in rows)
    span = study.job.stop - study.job.start
    print(
        f"{len(rows)} runs ({len(rows) - failed} ok, {failed} failed) of {span:g} s "
        f"at {study.job.step:g} s in {time.perf_counter() - started:.1f} s on {where}; wrote {out}"
    )
    if args.plot:
        title = f"{Path(args.scenario).stem}: {study.job.stop - study.job.start:g} s at {study.job.step:g} s"
        display = {a.name: (a.unit, *study.display(a.name, a.unit)) for a in axes if a.unit}
        plot_study(rows, list(points[0]), args.plot, title=title, display=display)
        print(f"wrote {args.plot}")
    return 0


class _no_latch:  # noqa: N801 - stands where a SignalLatch would
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: object) -> None:
        return None


def _steps(sc, result) -> int:
    """[1] The communication steps of a complete run (its rows may be fewer)."""
    from .cosim import result_rows

    return int(result_rows(sc.start, float(result["time"][-1]), sc.step)) - 1


def host_environment() -> dict[str, str]:
    """The environment a non-Python FMI host needs to run this project's pythonfmu FMUs
    with this Python: its shared libpython preloaded, and its home (the FMUs import only
    the standard library and what they bundle, so no PYTHONPATH)."""
    import sysconfig

    libdir, soname = sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("INSTSONAME")
    lib = Path(libdir or "", soname or "")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not lib.is_file():
        raise OSError(
            f"this Python ({sys.executable}) has no shared libpython (it was built without "
            "--enable-shared): a non-Python host cannot load pythonfmu FMUs with it"
        )
    return {"LD_PRELOAD": str(lib), "PYTHONHOME": sys.base_prefix}


def _cmd_host_env(args: argparse.Namespace) -> int:
    for name, value in host_environment().items():
        print(f"export {name}={value}")
    return 0


def _cmd_cross_check(args: argparse.Namespace) -> int:
    from .build import ensure_built
    from .verification.crosscheck import write_cross_check

    ensure_built(args.build_dir)
    for folder in write_cross_check(args.build_dir, args.out):
        print(folder)
    return 0


def _split_ssv(text: str) -> tuple[str, str]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise ValueError(f"--ssv {text!r}: expected component=file.ssv")
    return name, path


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `lorentz-fmu` console script; returns the exit code."""
    parser = argparse.ArgumentParser(prog="lorentz-fmu", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p_build = sub.add_parser("build", help="build every FMU (default into ./build)")
    p_build.add_argument("--out", help="output folder (default: build, or build/native with --native)")
    p_build.add_argument(
        "--native", action="store_true", help="compile the native C units (no Python inside) instead"
    )
    p_build.set_defaults(func=_cmd_build)
    p_sim = sub.add_parser("simulate", help="run a scenario (TOML) by fmpy-driven co-simulation")
    p_sim.add_argument(
        "scenario", help="scenario: a TOML file (examples/reference_spinner.toml) or an .ssp package"
    )
    p_sim.add_argument("--stop", type=float, help="stop time [s] (overrides the file)")
    p_sim.add_argument("--step", type=float, help="communication step [s] (overrides the file)")
    p_sim.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="UNIT.NAME=VALUE",
        help="set a parameter, e.g. --set torque.Q=1.0, a Boolean one to true or false (repeatable)",
    )
    p_sim.add_argument(
        "--output",
        action="append",
        default=[],
        metavar="UNIT.VAR",
        help="a column of the CSV (repeatable; replaces the file's outputs), an FMU output such as "
        "attitude.wz or a derived one: attitude.spin_ra, spin_dec, spin_drift [deg], spin_rate [rad/s]",
    )
    p_sim.add_argument(
        "--output-interval",
        metavar="INTERVAL",
        help="a CSV row every INTERVAL: seconds (60, '60 s', '10 min', '1 h', '1 d'; a whole multiple "
        "of the step) or steps ('100 steps'); default every step. The first and last rows are always written",
    )
    p_sim.add_argument("--out", help="CSV file to write (default: <scenario>.csv)")
    p_sim.add_argument("--plot", metavar="PNG", help="also write a figure of the run")
    p_sim.add_argument(
        "--scheme",
        choices=["auto", "hold", "extrapolate", "predictor-corrector"],
        help="coupling scheme (overrides the file; default auto)",
    )
    p_sim.add_argument(
        "--ssv",
        action="append",
        default=[],
        metavar="COMPONENT=FILE.ssv",
        help="with an .ssp: replace a component's parameters from a parameter set (repeatable)",
    )
    p_sim.add_argument("--build-dir", default="build", help="where the units are (built if missing)")
    p_sim.add_argument(
        "--native",
        action="store_true",
        help="run the native C build of the units (in <build-dir>/native, compiled if missing or stale)",
    )
    p_sim.add_argument(
        "--engine",
        choices=["python", "native", "auto"],
        default="auto",
        help="the co-simulation loop: auto (default: the C loop when every unit is native, as with "
        "--native; else Python), python, or native (in C, bit-identical; native units only)",
    )
    p_sim.set_defaults(func=_cmd_simulate)
    p_sw = sub.add_parser(
        "sweep",
        help="run a scenario over many parameter values (one Dask task per run), one CSV row per run",
        description="SPEC: a list v1,v2,... | linspace:lo:hi:n | logspace:a:b:n (10**a..10**b) | "
        "uniform:lo:hi | loguniform:lo:hi (random, with --samples), optionally followed by a space and a "
        "unit ('linspace:0:90:7 deg'). Several --vary make a grid. See docs/studies.md.",
    )
    p_sw.add_argument("scenario", help="scenario: a TOML file or an .ssp package")
    p_sw.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="UNIT.NAME=SPEC",
        help="a varied parameter, e.g. --vary torque.Q=logspace:-6:0:7 (repeatable: a grid)",
    )
    p_sw.add_argument("--samples", type=int, help="random draws of the uniform/loguniform parameters")
    p_sw.add_argument("--seed", type=int, default=0, help="seed of the random draws (default 0)")
    p_sw.add_argument(
        "--workers",
        type=int,
        help="worker processes of the local Dask cluster (default: the CPU count; 1 without Dask: serial)",
    )
    p_sw.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler, e.g. tcp://host:8786")
    p_sw.add_argument(
        "--out", help="CSV (or .parquet, with the CSV beside it) of the study (default: <scenario>_study.csv)"
    )
    p_sw.add_argument("--plot", metavar="PNG", help="also draw the summary against the first --vary")
    p_sw.add_argument("--stop", type=float, help="stop time [s] of every run (overrides the file)")
    p_sw.add_argument("--step", type=float, help="communication step [s] (overrides the file)")
    p_sw.add_argument(
        "--set", action="append", default=[], metavar="UNIT.NAME=VALUE", help="a fixed parameter (repeatable)"
    )
    p_sw.add_argument("--scheme", choices=["auto", "hold", "extrapolate", "predictor-corrector"])
    p_sw.add_argument(
        "--output-interval",
        metavar="INTERVAL",
        help="rows each run keeps for its summary, e.g. '10 min' or '100 steps' (default every step; "
        "with an interval the peak torque is the largest of the kept rows)",
    )
    p_sw.add_argument("--build-dir", default="build", help="where the units are (built if missing)")
    p_sw.add_argument("--native", action="store_true", help="run the native C build of the units")
    p_sw.add_argument("--engine", choices=["python", "native", "auto"], default="auto")
    p_sw.set_defaults(func=_cmd_sweep)
    p_env = sub.add_parser("host-env", help="print what a non-Python FMI host needs to load the FMUs")
    p_env.set_defaults(func=_cmd_host_env)
    p_cc = sub.add_parser(
        "cross-check", help="write FMI cross-check folders (FMU, inputs, reference, options)"
    )
    p_cc.add_argument("--out", default="cross-check", help="output folder (default: cross-check)")
    p_cc.add_argument("--build-dir", default="build", help="where the units are (built if missing)")
    p_cc.set_defaults(func=_cmd_cross_check)
    args = parser.parse_args(argv)
    previous = {}
    _STOPS.reset()
    unraisable = sys.unraisablehook

    def quiet_stops(info) -> None:  # a stop raised in a finalizer: _STOPS has it, no traceback
        if not isinstance(info.exc_value, _Stopped):
            unraisable(info)

    if args.command in ("simulate", "sweep") and threading.current_thread() is threading.main_thread():
        sys.unraisablehook = quiet_stops
        # Before and after the run (no unit loaded), a signal ends the command at once, with
        # its temporary folders removed; during the run simulate() defers it to a step boundary.
        for s in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(s) is not signal.SIG_IGN:  # e.g. SIGINT in a background job
                previous[s] = signal.signal(s, _STOPS)
    try:
        code = args.func(args)
        if code == 0:
            _STOPS.check()  # a signal whose raise a finalizer swallowed
        return code
    except _Stopped as exc:
        done = _STOPS.after or "before the run; nothing written"
        print(f"lorentz-fmu {args.command}: stopped by {_signal_name(exc.signum)} {done}", file=sys.stderr)
        return 128 + exc.signum
    except (ValueError, OSError, KeyError, NativeBuildError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"lorentz-fmu {args.command}: error: {msg}", file=sys.stderr)
        return 2
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        sys.unraisablehook = unraisable


if __name__ == "__main__":
    sys.exit(main())
