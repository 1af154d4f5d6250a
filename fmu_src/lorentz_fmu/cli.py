"""The `lorentz-fmu` command: build the units, run a scenario."""

from __future__ import annotations

import argparse
import atexit
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path


def _cmd_build(args: argparse.Namespace) -> int:
    from .build import build_all

    for path in build_all(args.out):
        print(path)
    return 0


class _Progress:
    """A progress bar on stderr, shown only once a run has taken more than a second."""

    def __init__(self, label: str):
        self.label, self.start, self.last, self.shown = label, time.perf_counter(), 0.0, False
        self.tty = sys.stderr.isatty()

    def __call__(self, k: int, n: int) -> None:
        now = time.perf_counter()
        if now - self.start < 1.0 or (now - self.last < (0.2 if self.tty else 5.0) and k < n):
            return
        self.last, self.shown = now, True
        frac = k / n
        bar = "#" * int(30 * frac)
        eta = (now - self.start) * (1 - frac) / max(frac, 1e-9)
        line = f"{self.label} [{bar:<30}] {100 * frac:5.1f}% {k}/{n} steps, {eta:.0f} s left"
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.shown and self.tty:
            print(file=sys.stderr)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from fmpy.util import write_csv

    from . import scenario as scn
    from .build import ensure_built
    from .cosim import CoSimulationError, simulate
    from .plot import plot_columns, plot_coupled

    if str(args.scenario).endswith(".ssp"):
        from .ssp import load_ssp

        overrides = dict(_split_ssv(text) for text in args.ssv)
        workdir = tempfile.mkdtemp(prefix="lorentz_fmu_ssp_")  # the package's FMUs, removed at exit
        atexit.register(shutil.rmtree, workdir, ignore_errors=True)
        sc = load_ssp(args.scenario, overrides, workdir=workdir)
    elif args.ssv:
        raise scn.ScenarioError("--ssv applies to an .ssp package, not to a TOML scenario")
    else:
        sc = scn.load(args.scenario, build_dir=args.build_dir)
    scn.apply_overrides(sc, args.stop, args.step, args.set)
    if args.scheme:
        sc.scheme = args.scheme
    build_dir = Path(args.build_dir).resolve()
    # The units this project builds come from its present sources: missing or stale, rebuild.
    if any(Path(p).resolve().parent == build_dir for p in sc.units.values()) and ensure_built(build_dir):
        print(f"built the units into {args.build_dir}/ from the installed sources", file=sys.stderr)
    kinds = {n: Path(p).stem for n, p in sc.units.items()}
    torque = next((n for n, k in kinds.items() if k == "LorentzTorque"), None)
    attitude = next((n for n, k in kinds.items() if k == "RigidBodyAttitude"), None)
    if not sc.outputs:
        sc.outputs = list(dict.fromkeys(c.source for c in sc.connections))
    if args.plot:
        if torque is None or attitude is None:
            raise scn.ScenarioError(
                "--plot draws a LorentzTorque-RigidBodyAttitude pair; this scenario has none"
            )
        sc.outputs += [c for c in plot_columns(torque, attitude) if c not in sc.outputs]
    scn.validate(sc)
    out = Path(args.out) if args.out else Path(f"{Path(args.scenario).stem}.csv")
    progress = _Progress(Path(args.scenario).stem)
    started = time.perf_counter()
    try:
        result = simulate(progress=progress, **sc.run_kwargs())
    except CoSimulationError as exc:
        progress.close()
        write_csv(str(out), exc.result)
        print(f"lorentz-fmu simulate: {exc}", file=sys.stderr)
        print(
            f"lorentz-fmu simulate: the {len(exc.result)} rows recorded before the failure are in {out}",
            file=sys.stderr,
        )
        return 1
    progress.close()
    elapsed = time.perf_counter() - started
    write_csv(str(out), result)
    n = len(result) - 1
    print(
        f"{n} steps of {sc.step:g} s to t = {result['time'][-1]:g} s in {elapsed:.1f} s "
        f"({n / elapsed:.0f} steps/s), {sc.frame} frame, {sc.algorithm}, scheme {sc.scheme}; wrote {out}"
    )
    if args.plot:
        q = sc.parameters.get(torque, {}).get("Q", "default")
        title = f"{Path(args.scenario).stem}: Q = {q} C, step {sc.step:g} s, {sc.frame}-frame torque"
        plot_coupled(result, args.plot, torque, attitude, title=title)
        print(f"wrote {args.plot}")
    return 0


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
    p_build.add_argument("--out", default="build", help="output folder (default: build)")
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
        help="set a parameter, e.g. --set torque.Q=1.0 (repeatable)",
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
    p_sim.set_defaults(func=_cmd_simulate)
    p_env = sub.add_parser("host-env", help="print what a non-Python FMI host needs to load the FMUs")
    p_env.set_defaults(func=_cmd_host_env)
    p_cc = sub.add_parser(
        "cross-check", help="write FMI cross-check folders (FMU, inputs, reference, options)"
    )
    p_cc.add_argument("--out", default="cross-check", help="output folder (default: cross-check)")
    p_cc.add_argument("--build-dir", default="build", help="where the units are (built if missing)")
    p_cc.set_defaults(func=_cmd_cross_check)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError, KeyError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"lorentz-fmu {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
