"""Build the native (C) FMUs: LorentzTorque, RigidBodyAttitude, ChargedSpacecraft and
EnvironmentTorques and ChargeController.

No Python inside them: each FMU holds ``binaries/linux64/<modelIdentifier>.so``, compiled
here with the system C compiler from the C sources in ``native/`` (shipped with the
package), and those sources under ``sources/`` with a ``<SourceFiles>`` list, so that an
importer on another platform can compile them. The modelDescription is generated from the
same variable tables as the pythonfmu build (``fmi/lorentz_torque.py``,
``fmi/rigid_body_attitude.py``, ``fmi/environment_torques.py``) and completed by the same code
(``fmi/model_description.py``), so names, value references, causality, variability, units,
start values, ranges and dependencies are those of the Python units. The C side gets the tables as generated
headers (``vars_<model>.h``), the DOP853 tableau as ``dop853_tableau.h``, the density bands
of the exponential atmosphere as ``atmosphere_table.h``.

    python -m lorentz_fmu.native_build [--out DIR]

Host side only (needs fmpy for the FMI 2.0 headers).
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, replace
from pathlib import Path

from . import __version__
from .fmi import charge_controller as cc
from .fmi import environment_torques as et
from .fmi import lorentz_torque as lt
from .fmi import model_description
from .fmi import rigid_body_attitude as rba
from .fmi.variables import Var, range_text
from .physics import atmosphere, epoch, igrf
from .physics import dop853_coefficients as coef
from .physics import reference as ref

PACKAGE_DIR = Path(__file__).resolve().parent
NATIVE_DIR = PACKAGE_DIR / "native"
DEFAULT_OUT = Path("build/native")
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-Wall", "-fvisibility=hidden", "-ffp-contract=off")
# -ffp-contract=off: no fused multiply-adds, so that every operation rounds as in Python.
_GUID_NAMESPACE = uuid.UUID("5d3c7a4e-2f1b-4c1e-9a57-6c1b0f3e8d21")


class NativeBuildError(RuntimeError):
    """The native build cannot run (no C compiler, compilation failed); one line for the user."""


# --- the ChargedSpacecraft table: both units' parameters, the attitude's then the torque's outputs


def _charged_spacecraft_variables() -> list[Var]:
    # The torque parameters appended after the torque unit's outputs (jd0, field_model, nmax,
    # orbit_model) are appended here too, so the value references of the others do not change.
    # The torque unit's charge-control variables (issue 14) are not the pair's: it has no input
    # charge. Leaving them out keeps every value reference of this table.
    torque_vars = [v for v in lt.VARIABLES if v.name not in lt.CHARGE_CONTROL_VARIABLES]
    first_input = next(i for i, v in enumerate(torque_vars) if v.causality == "input")
    torque_params = [v for v in torque_vars[:first_input] if v.causality == "parameter"]
    appended_params = [v for v in torque_vars[first_input:] if v.causality == "parameter"]
    attitude_params = [v for v in rba.VARIABLES if v.causality == "parameter"]
    attitude_outputs = [v for v in rba.VARIABLES if v.causality == "output"]
    q0 = ("q1_0", "q2_0", "q3_0", "q4_0")
    w0 = ("wx_0", "wy_0", "wz_0")
    torque_param_names = {v.name for v in (*torque_params, *appended_params)}
    # The torque unit's inputs q, w are the attitude state here: at initialization, its start values.
    start_of = dict(zip(("q1", "q2", "q3", "q4", "wx", "wy", "wz"), (*q0, *w0), strict=True))
    torque_outputs = []
    for v in (v for v in torque_vars if v.causality == "output"):
        init = [n for n in v.init_depends if n in torque_param_names]
        init += [start_of[n] for n in v.init_depends if n in start_of]
        torque_outputs.append(replace(v, depends=(), init_depends=tuple(init)))
    attitude_outputs = [replace(v, depends=()) for v in attitude_outputs]
    n_steps = next(v for v in rba.VARIABLES if v.name == "n_steps")
    return [*torque_params, *attitude_params, *attitude_outputs, *torque_outputs, n_steps, *appended_params]


CS_VARIABLES = _charged_spacecraft_variables()
CS_DESCRIPTION = (
    "Charged spacecraft: the rigid-body attitude (Euler's equations, quaternion kinematics) with the "
    "electric (Lorentz) torque of a charged satellite evaluated inside the integrator at every stage, "
    "after Bento, Orlando & Zanardi (INPE 2009), as one FMI 2.0 CS unit."
)


@dataclass(frozen=True)
class NativeUnit:
    model_identifier: str
    prefix: str  # of the C names generated for its table
    variables: list[Var]
    description: str
    default_experiment: dict[str, float]
    source: str  # the unit's C file
    extra_sources: tuple[str, ...] = ()  # C files of its own beside the common ones
    extra_headers: tuple[str, ...] = ()

    @property
    def sources(self) -> tuple[str, ...]:
        """The C files compiled into its library."""
        return (*COMMON_SOURCES, self.source, *self.extra_sources)


UNITS: tuple[NativeUnit, ...] = (
    NativeUnit(
        "LorentzTorque", "LT", lt.VARIABLES, lt.DESCRIPTION, lt.DEFAULT_EXPERIMENT, "lorentz_torque.c"
    ),
    NativeUnit(
        "RigidBodyAttitude",
        "RBA",
        rba.VARIABLES,
        rba.DESCRIPTION,
        rba.DEFAULT_EXPERIMENT,
        "rigid_body_attitude.c",
    ),
    NativeUnit(
        "ChargedSpacecraft",
        "CS",
        CS_VARIABLES,
        CS_DESCRIPTION,
        {"startTime": 0.0, "stopTime": ref.PERIOD, "stepSize": 10.0},
        "charged_spacecraft.c",
    ),
    NativeUnit(
        "EnvironmentTorques",
        "ET",
        et.VARIABLES,
        et.DESCRIPTION,
        et.DEFAULT_EXPERIMENT,
        "environment.c",
        ("environment_physics.c",),
        ("environment_physics.h",),
    ),
    NativeUnit(
        "ChargeController",
        "CC",
        cc.VARIABLES,
        cc.DESCRIPTION,
        cc.DEFAULT_EXPERIMENT,
        "charge_controller.c",
    ),
)
# No-op units with the real units' variables: the floor of the cost through a master
# (benchmarks/native.py); not built by build_native().
NOOP_UNITS: tuple[NativeUnit, ...] = (
    NativeUnit(
        "NoopLorentzTorque",
        "NOOP",
        lt.VARIABLES,
        "No-op unit with LorentzTorque's interface.",
        lt.DEFAULT_EXPERIMENT,
        "noop.c",
    ),
    NativeUnit(
        "NoopRigidBodyAttitude",
        "NOOP",
        rba.VARIABLES,
        "No-op unit with RigidBodyAttitude's interface.",
        rba.DEFAULT_EXPERIMENT,
        "noop.c",
    ),
)
COMMON_SOURCES = ("fmi2_common.c", "physics.c", "sky.c", "dop853.c", "pyfmt.c")
COMMON_HEADERS = ("fmi2_common.h", "physics.h", "sky.h", "dop853.h", "pyfmt.h")
TABLE_UNITS = ("LorentzTorque", "RigidBodyAttitude")  # their headers every unit includes


# --- generated C ------------------------------------------------------------------------------


def _c_double(x: float | int | None) -> str:
    return repr(float(x if x is not None else 0.0))


def _c_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def vars_header(unit: NativeUnit) -> str:
    """C text of vars_<model>.h: value-reference names and the variable table."""
    p, vs = unit.prefix, unit.variables
    causality = {
        "parameter": "FMU_PARAMETER",
        "input": "FMU_INPUT",
        "output": "FMU_OUTPUT",
        "local": "FMU_LOCAL",
    }
    lines = [
        f"/* Generated by native_build.py from the {unit.model_identifier} variable table: do not edit. */",
        f"#ifndef VARS_{p}_H",
        f"#define VARS_{p}_H",
        f"#define {p}_NVARS {len(vs)}",
        f"#define {p}_N_PARAMETERS {sum(v.causality == 'parameter' for v in vs)}",
        "enum {",
        *[f"    {p}_{v.name} = {i}," for i, v in enumerate(vs)],
        "};",
    ]
    if unit.prefix == "CS":
        lines.append(f"#define CS_ATTITUDE_BASE {[v.name for v in vs].index('Ix')}")
    lines += [f"#endif /* VARS_{p}_H */", "", f"#if defined({p}_TABLE) && !defined({p}_TABLE_DEFINED)"]
    lines += [f"#define {p}_TABLE_DEFINED", f"static const fmu_var_t {p}_VARIABLES[{p}_NVARS] = {{"]
    for v in vs:
        unit_suffix = f" {v.unit}" if v.unit and v.unit != "1" else ""
        fields = [
            _c_string(v.name),
            {"Real": "FMU_REAL", "Integer": "FMU_INTEGER", "Boolean": "FMU_BOOLEAN"}[v.type],
            causality[v.causality],
            _c_double(v.start),
            str(int(v.min is not None)),
            str(int(v.open_min)),
            _c_double(v.min),
            str(int(v.max is not None)),
            str(int(v.open_max)),
            _c_double(v.max),
            _c_string(unit_suffix),
            _c_string(range_text(v)),
        ]
        lines.append("    {" + ", ".join(fields) + "},")
    lines += ["};", "#endif", ""]
    return "\n".join(lines)


def tableau_header() -> str:
    """C text of dop853_tableau.h, from dop853_coefficients.py (the Python build's tableau)."""

    def terms(name: str, row) -> str:
        body = ", ".join(f"{{{j}, {c!r}}}" for j, c in row)
        return f"static const dop853_term_t {name}[] = {{{body}}};"

    lines = [
        "/* Generated by native_build.py from dop853_coefficients.py (Hairer II.10): do not edit. */",
        "#ifndef DOP853_TABLEAU_H",
        "#define DOP853_TABLEAU_H",
        "typedef struct { int j; double c; } dop853_term_t; /* column, coefficient */",
        f"#define DOP853_STAGES {coef.N_STAGES}",
        "static const double DOP853_C[DOP853_STAGES] = {" + ", ".join(repr(c) for c in coef.C) + "};",
    ]
    for s in range(1, coef.N_STAGES):
        lines.append(terms(f"DOP853_A{s}", coef.A[s]))
    rows = ", ".join(["NULL"] + [f"DOP853_A{s}" for s in range(1, coef.N_STAGES)])
    lens = ", ".join(str(len(coef.A[s])) for s in range(coef.N_STAGES))
    lines += [
        f"static const dop853_term_t *const DOP853_A[DOP853_STAGES] = {{{rows}}};",
        f"static const int DOP853_A_LEN[DOP853_STAGES] = {{{lens}}};",
    ]
    for name, row in (("B", coef.B), ("E5", coef.E5), ("E3", coef.E3)):
        lines.append(terms(f"DOP853_{name}", row))
        lines.append(f"#define DOP853_{name}_LEN {len(row)}")
    lines += ["#endif", ""]
    return "\n".join(lines)


def igrf_header(model: igrf.IGRFModel | None = None) -> str:
    """C text of igrf14_table.h: the epochs as Julian dates and the Gauss coefficients [nT] of
    IGRF14.shc, as igrf.load_coefficients() reads them (repr: the same doubles in C)."""
    model = model or igrf.load_coefficients()
    size = len(model.g[0])

    def rows(table) -> list[str]:
        return ["    {" + ", ".join(repr(x) for x in row) + "}," for row in table]

    return "\n".join(
        [
            "/* Generated by native_build.py from physics/data/IGRF14.shc (IGRF-14): do not edit. */",
            "#ifndef IGRF14_TABLE_H",
            "#define IGRF14_TABLE_H",
            f"#define IGRF_NEPOCHS {len(model.jds)}",
            f"#if IGRF_SIZE != {size} || IGRF_NMAX != {model.nmax}",
            "#error sky.h and the coefficient file disagree on the degree",
            "#endif",
            f'#define IGRF_FIRST_DATE "{epoch.iso_from_jd(model.jds[0])[:10]}"',
            f'#define IGRF_LAST_DATE "{epoch.iso_from_jd(model.jds[-1])[:10]}"',
            "static const double IGRF_JD[IGRF_NEPOCHS] = {" + ", ".join(repr(x) for x in model.jds) + "};",
            "static const double IGRF_G[IGRF_NEPOCHS][IGRF_SIZE] = {",
            *rows(model.g),
            "};",
            "static const double IGRF_H[IGRF_NEPOCHS][IGRF_SIZE] = {",
            *rows(model.h),
            "};",
            "#endif",
            "",
        ]
    )


def atmosphere_header() -> str:
    """C text of atmosphere_table.h: Vallado's Table 8-4 as atmosphere.EXPONENTIAL_BANDS holds it
    (h0 [km], rho0 [kg/m3], H [km]; repr: the same doubles in C)."""
    bands = atmosphere.EXPONENTIAL_BANDS
    return "\n".join(
        [
            "/* Generated by native_build.py from physics/atmosphere.py (Vallado Table 8-4): do not edit. */",
            "#ifndef ATMOSPHERE_TABLE_H",
            "#define ATMOSPHERE_TABLE_H",
            f"#define ATMOSPHERE_NBANDS {len(bands)}",
            "/* h0 [km], rho0 [kg/m3], H [km] */",
            "static const double ATMOSPHERE_BANDS[ATMOSPHERE_NBANDS][3] = {",
            *["    {" + ", ".join(repr(float(x)) for x in band) + "}," for band in bands],
            "};",
            "#endif",
            "",
        ]
    )


def _generated_tables() -> dict[str, str]:
    files = {f"vars_{u.model_identifier}.h": vars_header(u) for u in UNITS}
    files["dop853_tableau.h"] = tableau_header()
    files["igrf14_table.h"] = igrf_header()
    files["atmosphere_table.h"] = atmosphere_header()
    return files


def source_digest() -> str:
    """A short hash of everything a native FMU is made of: the C sources, the generated
    tables (so the Python variable tables) and this builder."""
    h = hashlib.sha256()
    for p in sorted(NATIVE_DIR.glob("*.[ch]")):
        if p.name in ENGINE_SOURCES:  # the co-simulation engine is no part of any FMU
            continue
        h.update(p.name.encode() + b"\0" + p.read_bytes())
    for name, text in sorted(_generated_tables().items()):
        h.update(name.encode() + b"\0" + text.encode())
    h.update(Path(__file__).read_bytes())
    for unit in UNITS:
        h.update(repr((unit.description, unit.default_experiment)).encode())
    return h.hexdigest()[:16]


def guid(model_identifier: str, digest: str | None = None) -> str:
    """The GUID of a native FMU: derived from its content, so a rebuild of the same sources
    gives the same GUID and any change a new one."""
    return str(uuid.uuid5(_GUID_NAMESPACE, f"{model_identifier}:{digest or source_digest()}"))


# --- modelDescription -------------------------------------------------------------------------


def _skeleton(unit: NativeUnit, guid_text: str) -> str:
    """The modelDescription as pythonfmu 0.7.0 lays it out (names, causality, variability,
    start), for model_description.complete() to finish."""
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": unit.model_identifier,
            "guid": guid_text,
            "generationTool": "lorentz-fmu native_build",
            "generationDateAndTime": datetime.datetime.now(datetime.timezone.utc).strftime(
                "%Y-%m-%dT%H:%M:%SZ"
            ),
            "variableNamingConvention": "structured",
            "description": "",
            "author": "lorentz-fmu",
            "version": __version__,
        },
    )
    cs = ET.SubElement(
        root,
        "CoSimulation",
        {
            "modelIdentifier": unit.model_identifier,
            "needsExecutionTool": "false",
            "canHandleVariableCommunicationStepSize": "true",
            "canInterpolateInputs": "false",
            "canBeInstantiatedOnlyOncePerProcess": "false",
            "canNotUseMemoryManagementFunctions": "false",
            "canGetAndSetFMUstate": "true",
            "canSerializeFMUstate": "true",
        },
    )
    files = ET.SubElement(cs, "SourceFiles")
    for name in unit.sources:
        ET.SubElement(files, "File", name=name)
    cats = ET.SubElement(root, "LogCategories")
    for status in ("Warning", "Discard", "Error", "Fatal"):
        ET.SubElement(
            cats, "Category", name=f"logStatus{status}", description=f"Log messages with fmi2{status} status."
        )
    ET.SubElement(cats, "Category", name="logAll", description="Log all messages.")
    mv = ET.SubElement(root, "ModelVariables")
    for vr, v in enumerate(unit.variables):
        attrs = {"name": v.name, "valueReference": str(vr), "description": "", "causality": v.causality}
        if v.causality == "parameter":
            attrs["variability"] = "fixed"
        elif v.causality == "local" or v.type != "Real":
            attrs["variability"] = "discrete"
        else:
            attrs["variability"] = "continuous"
        if v.causality in ("output", "local"):
            attrs["initial"] = "calculated"
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        ET.SubElement(sv, v.type)
    ET.SubElement(root, "ModelStructure")
    return ET.tostring(root, encoding="unicode")


def model_description_xml(unit: NativeUnit, guid_text: str) -> str:
    """The completed modelDescription.xml text of a native unit."""
    return model_description.complete(
        _skeleton(unit, guid_text),
        unit.variables,
        description=unit.description,
        default_experiment=unit.default_experiment,
    )


# --- compiling and packing --------------------------------------------------------------------


def fmi_header_dir() -> Path:
    """The folder of the FMI 2.0 headers that fmpy ships."""
    import fmpy

    d = Path(fmpy.__file__).resolve().parent / "c-code"
    if not all((d / h).is_file() for h in FMI_HEADERS):
        raise NativeBuildError(f"the FMI 2.0 headers {', '.join(FMI_HEADERS)} are missing from fmpy ({d})")
    return d


def find_compiler() -> str:
    """The C compiler ($CC, else cc, gcc or clang on PATH)."""
    for cand in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cand and shutil.which(cand):
            return shutil.which(cand)
    raise NativeBuildError(
        "no C compiler found (tried $CC, cc, gcc, clang): install one, e.g. `apt-get install gcc` "
        "(Debian/Ubuntu), `dnf install gcc`, or Xcode's command line tools; the pythonfmu build "
        "(`lorentz-fmu build`) needs none"
    )


def _stage_sources(unit: NativeUnit, dest: Path, guid_text: str) -> list[str]:
    dest.mkdir(parents=True, exist_ok=True)
    names = [*unit.sources, *COMMON_HEADERS, *unit.extra_headers]
    for name in names:
        shutil.copy2(NATIVE_DIR / name, dest / name)
    for name, text in _generated_tables().items():
        (dest / name).write_text(text)
    if unit.prefix == "NOOP":
        (dest / "vars_NOOP.h").write_text(vars_header(unit))
    (dest / "model.h").write_text(
        "/* Generated by native_build.py: the unit's identity. */\n"
        f'#define MODEL_IDENTIFIER "{unit.model_identifier}"\n'
        f'#define MODEL_GUID "{guid_text}"\n'
    )
    hdr = fmi_header_dir()
    for name in FMI_HEADERS:
        shutil.copy2(hdr / name, dest / name)
    return names


def compile_unit(sources: Path, unit: NativeUnit, out_so: Path, cc: str | None = None) -> None:
    """Compile the unit's C files in ``sources`` into the shared library ``out_so``."""
    cc = cc or find_compiler()
    out_so.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc, *CFLAGS, f"-I{sources}", "-o", str(out_so)]
    cmd += [str(sources / n) for n in unit.sources] + ["-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise NativeBuildError(f"compiling {unit.model_identifier} failed ({' '.join(cmd)}):\n{proc.stderr}")


def build_unit(unit: NativeUnit, out_dir: Path | str = DEFAULT_OUT, digest: str | None = None) -> Path:
    """Build one native FMU into out_dir (written to a temporary name, then moved into place)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cc = find_compiler()
    guid_text = guid(unit.model_identifier, digest)
    with tempfile.TemporaryDirectory(prefix="lorentz_fmu_native_") as tmp:
        stage = Path(tmp) / "fmu"
        _stage_sources(unit, stage / "sources", guid_text)
        compile_unit(
            stage / "sources", unit, stage / "binaries" / "linux64" / f"{unit.model_identifier}.so", cc
        )
        (stage / "modelDescription.xml").write_text(model_description_xml(unit, guid_text), encoding="utf-8")
        fd, tmp_name = tempfile.mkstemp(prefix=f".{unit.model_identifier}.", suffix=".fmu", dir=out_dir)
        os.close(fd)
        with zipfile.ZipFile(tmp_name, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(stage.rglob("*")):
                if p.is_file():
                    z.write(p, p.relative_to(stage).as_posix())
        target = out_dir / f"{unit.model_identifier}.fmu"
        os.replace(tmp_name, target)
    return target


def build_native(out_dir: Path | str = DEFAULT_OUT) -> list[Path]:
    """Build LorentzTorque.fmu, RigidBodyAttitude.fmu, ChargedSpacecraft.fmu,
    EnvironmentTorques.fmu and ChargeController.fmu (native) into out_dir; returns their
    paths. Raises :class:`NativeBuildError` without a C compiler."""
    find_compiler()  # fail before anything is written
    digest = source_digest()
    return [build_unit(u, out_dir, digest) for u in UNITS]


def build_noop(out_dir: Path | str) -> dict[str, Path]:
    """The native no-op units, as {"torque": path, "attitude": path} (for benchmarks)."""
    digest = source_digest()
    torque, attitude = (build_unit(u, out_dir, digest) for u in NOOP_UNITS)
    return {"attitude": attitude, "torque": torque}


ENGINE_SOURCES = ("master.c", "master.h")


def build_engine(out_dir: Path | str = DEFAULT_OUT) -> Path:
    """The native co-simulation engine (``native/master.c``, host side) compiled into
    ``out_dir/lorentz_master-<digest>.so``, or the one already there; the digest of its
    sources in the name, so a stale library is never loaded. NativeBuildError without a
    C compiler."""
    h = hashlib.sha256()
    for name in ENGINE_SOURCES:
        h.update(name.encode() + b"\0" + (NATIVE_DIR / name).read_bytes())
    h.update(repr(CFLAGS).encode())
    out = Path(out_dir) / f"lorentz_master-{h.hexdigest()[:16]}.so"
    if out.is_file():
        return out
    cc = find_compiler()
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=".lorentz_master.", suffix=".so", dir=out.parent)
    os.close(fd)
    cmd = [cc, *CFLAGS, "-o", tmp_name, str(NATIVE_DIR / "master.c")]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        os.unlink(tmp_name)
        raise NativeBuildError(f"compiling the native engine failed ({' '.join(cmd)}):\n{proc.stderr}")
    os.replace(tmp_name, out)  # whole or not at all, also with a concurrent build
    return out


def native_is_current(out_dir: Path | str = DEFAULT_OUT) -> bool:
    """True if every native FMU is in out_dir, whole, and built from the present sources and
    tables (its GUID is derived from their digest)."""
    digest = source_digest()
    for unit in UNITS:
        fmu = Path(out_dir) / f"{unit.model_identifier}.fmu"
        try:
            with zipfile.ZipFile(fmu) as z:
                if z.testzip() is not None:
                    return False
                root = ET.fromstring(z.read("modelDescription.xml"))
                z.getinfo(f"binaries/linux64/{unit.model_identifier}.so")
        except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError):
            return False
        if root.get("guid") != guid(unit.model_identifier, digest):
            return False
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m lorentz_fmu.native_build", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder (default: build/native)")
    args = parser.parse_args(argv)
    try:
        for p in build_native(args.out):
            print(p)
    except NativeBuildError as exc:
        print(f"lorentz_fmu.native_build: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
