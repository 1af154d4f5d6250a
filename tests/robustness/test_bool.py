"""Boolean variables end to end (slice "bool"), on the test unit FlagProbe (fmi/flag_probe.py:
y = gain u, negated when the parameter invert differs from the input flip, 0 unless the
parameter enabled), built with pythonfmu and natively (the native no-op unit on the same
table: its outputs hold 0, its Boolean variables go through fmi2_common.c like a real unit's).

Covered: the modelDescription (xs:boolean start values, no unit, the schema, fmpy's
validator, the same variables in both builds); fmi2Get/SetBoolean round trips through fmpy,
FMU states and their bytes; refused calls (a wrong type, an output, a fixed parameter after
initialization, a damaged state); and the host side: TOML, --set, the API's start values,
.ssv parameter sets. Refusals run in a child process (pythonfmu answers them fmi2Fatal).
"""

from __future__ import annotations

import json
import shutil
import struct
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy
import pytest
from fmpy.validation import validate_fmu
from lorentz_fmu import api, cli, ssp
from lorentz_fmu.cosim.instance import FmuInstance
from lorentz_fmu.fmi import flag_probe as fp
from lorentz_fmu.fmi.variables import flag
from lorentz_fmu.scenario import Scenario, ScenarioError, parse_set, validate

HERE = Path(__file__).resolve().parent
SCHEMA = Path(fmpy.__file__).parent / "schema" / "fmi2" / "fmi2ModelDescription.xsd"
OK, ERROR, FATAL = 0, 3, 4
BUILDS = ("python", "native")
REFUSED = {"python": FATAL, "native": ERROR}  # pythonfmu has no fmi2Error path (guard.py)
BOOLEANS = [v for v in fp.VARIABLES if v.type == "Boolean"]


@pytest.fixture(scope="module")
def probes(tmp_path_factory) -> dict[str, Path]:
    """FlagProbe.fmu of each build (native: None without a C compiler)."""
    from lorentz_fmu.build import FmuTarget, build_unit
    from lorentz_fmu.native_build import NativeUnit
    from lorentz_fmu.native_build import build_unit as build_native_unit

    out = tmp_path_factory.mktemp("flag_probe")
    fmus = {"python": build_unit(FmuTarget("fmi.flag_probe", "FlagProbe"), out / "python"), "native": None}
    if shutil.which("cc") or shutil.which("gcc"):
        unit = NativeUnit("FlagProbe", "NOOP", fp.VARIABLES, fp.DESCRIPTION, fp.DEFAULT_EXPERIMENT, "noop.c")
        fmus["native"] = build_native_unit(unit, out / "native")
    return fmus


def probe_fmu(probes, build: str) -> Path:
    if probes[build] is None:
        pytest.skip("no C compiler")
    return probes[build]


def y_expected(gain: float, u: float, invert: bool, flip: bool, enabled: bool) -> float:
    """FlagProbe's y as its description states it, written independently of the unit."""
    if not enabled:
        return 0.0
    return -gain * u if invert ^ flip else gain * u


# --- the modelDescription --------------------------------------------------------------------


@pytest.mark.parametrize("build", BUILDS)
def test_boolean_variables_in_the_model_description(probes, build):
    from lxml import etree

    fmu = probe_fmu(probes, build)
    assert validate_fmu(str(fmu)) == []
    text = zipfile.ZipFile(fmu).read("modelDescription.xml")
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    assert schema.validate(etree.fromstring(text)), schema.error_log
    scalars = {sv.get("name"): sv for sv in ET.fromstring(text).iter("ScalarVariable")}
    for v in BOOLEANS:
        sv = scalars[v.name]
        (typed,) = list(sv)
        assert typed.tag == "Boolean", v.name
        # only a start value, as xs:boolean; outputs (initial="calculated") have none
        want = {} if v.causality == "output" else {"start": {True: "true", False: "false"}[v.start]}
        assert typed.attrib == want, (v.name, typed.attrib)
        assert sv.get("variability") == ("fixed" if v.causality == "parameter" else "discrete"), v.name


def test_both_builds_declare_the_same_variables(probes):
    native = probe_fmu(probes, "native")

    def declared(fmu):
        root = ET.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
        return [ET.canonicalize(ET.tostring(root.find(t))) for t in ("ModelVariables", "ModelStructure")]

    assert declared(native) == declared(probes["python"])


def test_a_boolean_flag_takes_only_a_bool():
    assert flag("x", True, "a switch").type == "Boolean"
    with pytest.raises(TypeError, match="x: start = 1 must be True or False"):
        flag("x", 1, "a switch")


# --- get/set through fmpy ----------------------------------------------------------------------


@pytest.mark.parametrize("build", BUILDS)
def test_boolean_parameter_and_input_round_trip_through_fmpy(probes, build):
    fmu = probe_fmu(probes, build)
    vr = {v.name: i for i, v in enumerate(fp.VARIABLES)}
    with FmuInstance(fmu, "p") as u:
        s = u.slave  # fmpy's FMU2Slave: its own getBoolean/setBoolean
        s.setupExperiment(startTime=0.0)
        s.setBoolean([vr["invert"], vr["enabled"]], [True, False])
        s.setReal([vr["u"]], [3.0])
        s.enterInitializationMode()
        assert s.getBoolean([vr["invert"], vr["enabled"], vr["flip"]]) == [True, False, False]
        s.exitInitializationMode()
        assert u.get(["invert", "enabled", "flip"]) == [True, False, False]
        assert type(u.get(["invert"])[0]) is bool
        if build == "python":  # the native no-op unit computes nothing
            assert u.get(["y"]) == [y_expected(2.0, 3.0, True, False, False)]
        # an input may change after initialization; a state keeps it, its bytes too
        s.setBoolean([vr["flip"]], [True])
        state = s.getFMUstate()
        data = s.serializeFMUstate(state)
        s.setBoolean([vr["flip"]], [False])
        assert s.getBoolean([vr["flip"]]) == [False]
        s.setFMUstate(state)
        assert s.getBoolean([vr["flip"]]) == [True]
        s.setBoolean([vr["flip"]], [False])
        restored = s.deSerializeFMUstate(data)
        s.setFMUstate(restored)
        assert s.getBoolean([vr["flip"], vr["invert"], vr["enabled"]]) == [True, True, False]
        if build == "python":
            assert u.get(["sign_negative"]) == [False]  # invert == flip
        s.freeFMUstate(state)
        s.freeFMUstate(restored)
        assert u.do_step(0.0, 0.1) == OK


def test_the_python_unit_computes_with_its_booleans(probes):
    cases = [(i, f, e) for i in (False, True) for f in (False, True) for e in (False, True)]
    with FmuInstance(probes["python"], "p") as u:
        u.initialize(0.0, values={"gain": 1.5, "u": -4.0, "invert": True, "enabled": True})
        for flip in (False, True):
            u.set({"flip": flip})
            assert u.get(["y", "sign_negative"]) == [y_expected(1.5, -4.0, True, flip, True), not flip]
    for invert, flip, enabled in cases:  # each combination, as parameters
        with FmuInstance(probes["python"], "p") as u:
            u.initialize(0.0, values={"invert": invert, "enabled": enabled, "flip": flip})
            assert u.get(["y"]) == [y_expected(2.0, 1.0, invert, flip, enabled)], (invert, flip, enabled)


def test_the_host_refuses_a_number_for_a_boolean(probes):
    with FmuInstance(probes["python"], "p") as u:
        with pytest.raises(TypeError, match=r"p\.invert is a Boolean variable: 1 is not True or False"):
            u.set({"invert": 1})


# --- refused calls (a child process: pythonfmu answers fmi2Fatal) -----------------------------

PROBE = """
from ctypes import c_double, c_int, c_size_t, c_uint
u = RawUnit(fmu)
vr = u.vr
def get_boolean(names):
    n = len(names)
    buf = (c_int * n)()
    st = u.call("fmi2GetBoolean", (c_uint * n)(*[vr[k] for k in names]), c_size_t(n), buf)
    return st, list(buf)
def set_boolean(names, values):
    n = len(names)
    return u.call("fmi2SetBoolean", (c_uint * n)(*[vr[k] for k in names]), c_size_t(n), (c_int * n)(*values))
out = {}
u.setup(0.0)
u.call("fmi2EnterInitializationMode")
out["getReal of a Boolean"] = (u.get_real([vr["invert"]])[0], u.last(ERROR))
out["getBoolean of a Real"] = (get_boolean(["gain"])[0], u.last(ERROR))
out["setBoolean of a Boolean output"] = (set_boolean(["sign_negative"], [1]), u.last(ERROR))
out["setInteger of a Boolean"] = (u.set_integer([vr["enabled"]], [0]), u.last(ERROR))
out["exit"] = (u.call("fmi2ExitInitializationMode"), "")
out["setBoolean of a parameter after initialization"] = (set_boolean(["invert"], [1]), u.last(ERROR))
out["values after the refusals"] = get_boolean(["invert", "enabled"])
out["setBoolean of an input"] = (set_boolean(["flip"], [1]), "")
out["flip"] = get_boolean(["flip"])
st, state = u.get_state()
st, data = u.serialize(state)
out["state"] = (st, data.hex())
u.free()
print(json.dumps(out))
"""


def run_probe(code: str, fmu: Path) -> dict:
    preamble = (
        f"import json, sys\nsys.path.insert(0, {str(HERE)!r})\nfrom raw_unit import *\nfmu = {str(fmu)!r}\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", preamble + textwrap.dedent(code)], capture_output=True, text=True
    )
    assert proc.returncode == 0, (
        f"child exited {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}"
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("build", BUILDS)
def test_wrong_type_output_and_late_parameter_calls_are_refused(probes, build):
    r = run_probe(PROBE, probe_fmu(probes, build))
    refused = REFUSED[build]
    for call, names in [
        ("getReal of a Boolean", ("invert", "Boolean")),
        ("getBoolean of a Real", ("gain", "Real")),
        ("setBoolean of a Boolean output", ("sign_negative", "output")),
        ("setInteger of a Boolean", ("enabled", "Boolean")),
        ("setBoolean of a parameter after initialization", ("invert", "fixed")),
    ]:
        status, message = r[call]
        assert status == refused, (call, r[call])
        assert all(n in message for n in names), (call, message)
    assert r["exit"][0] == OK
    assert r["values after the refusals"] == [OK, [0, 1]]  # nothing of a refused call applied
    assert r["setBoolean of an input"][0] == OK and r["flip"] == [OK, [1]]
    assert r["state"][0] == OK


def test_a_native_state_with_a_non_boolean_value_is_refused(probes):
    """The native state stores a Boolean as an int32 0 or 1 (fmu_state_t.i); 2 there, with a
    valid checksum, is refused: fmi2_common.c's layout and FNV-1a, rewritten here."""
    fmu = probe_fmu(probes, "native")
    r = run_probe(PROBE, fmu)
    data = bytearray.fromhex(r["state"][1])
    n_max = 80  # FMU_MAX_VARS
    offset = 24 + 8 * n_max + 4 * fp.VARIABLES.index(next(v for v in BOOLEANS if v.name == "invert"))
    assert struct.unpack_from("<i", data, offset)[0] == 0
    struct.pack_into("<i", data, offset, 2)
    struct.pack_into("<Q", data, 16, 0)
    h = 1469598103934665603
    for b in data:
        h = ((h ^ b) * 1099511628211) % 2**64
    struct.pack_into("<Q", data, 16, h)
    code = f"""
    u = RawUnit(fmu)
    st, state = u.deserialize(bytes.fromhex({data.hex()!r}))
    print(json.dumps([st, u.last(ERROR)]))
    """
    st, message = run_probe(code, fmu)
    assert st == ERROR and "out-of-range" in message, message


def test_a_python_state_with_a_non_boolean_value_is_refused(probes):
    code = """
    u = RawUnit(fmu)
    u.initialize(0.0)
    st, state = u.get_state()
    st, data = u.serialize(state)
    doc = json.loads(data)
    doc["vars"]["invert"] = 1
    st, bad = u.deserialize(json.dumps(doc).encode())
    print(json.dumps([u.set_state(bad), u.last(ERROR)]))
    """
    st, message = run_probe(code, probes["python"])
    assert st == FATAL and "variable invert = 1 is not a Boolean" in message, message


# --- host side: --set, TOML, the API, .ssv ------------------------------------------------------


def test_set_takes_true_and_false():
    assert parse_set("p.invert=true") == ("p", "invert", True)
    assert parse_set("p.invert= FALSE ") == ("p", "invert", False)
    assert parse_set("p.gain=1") == ("p", "gain", 1)  # a number stays a number
    with pytest.raises(ScenarioError, match=r"--set 'p.invert=yes': 'yes' is not a number, true or false"):
        parse_set("p.invert=yes")


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("invert", 1, "p.invert = 1 must be true or false (a Boolean)"),
        ("invert", 0.0, "p.invert = 0.0 must be true or false (a Boolean)"),
        ("invert", "true", "p.invert = 'true' must be true or false (a Boolean)"),
        ("gain", True, "p.gain = True must be a number"),
    ],
)
def test_a_scenario_value_of_the_wrong_type_names_its_key(probes, name, value, message):
    sc = Scenario(units={"p": probes["python"]}, parameters={"p": {name: value}}, connections=[])
    with pytest.raises(ScenarioError) as err:
        validate(sc)
    assert str(err.value) == message


def write_toml(tmp_path: Path, fmu: Path, parameters: str) -> Path:
    path = tmp_path / "flags.toml"
    path.write_text(
        textwrap.dedent(f"""
        connections = []
        [simulation]
        stop = 0.2
        step = 0.1
        outputs = ["p.y"]
        [units.p]
        fmu = "{fmu}"
        parameters = {{ {parameters} }}
        """)
    )
    return path


@pytest.mark.parametrize("build", BUILDS)
def test_a_toml_scenario_and_start_values_set_booleans(probes, build, tmp_path):
    fmu = probe_fmu(probes, build)
    path = write_toml(tmp_path, fmu, "invert = true, gain = 3.0")
    want = y_expected(3.0, 1.0, True, False, True) if build == "python" else 0.0
    for engine in ("python", "native") if build == "native" else ("python",):
        res = api.run_scenario(path, engine=engine)
        assert list(res["p.y"]) == [want] * 3, engine
        res = api.run_scenario(path, engine=engine, start_values={"p.enabled": False, "p.invert": False})
        assert list(res["p.y"]) == [0.0] * 3, engine
    with pytest.raises(ScenarioError, match=r"p\.enabled = 0 must be true or false"):
        api.run_scenario(path, start_values={"p.enabled": 0})


def test_cli_set_of_a_boolean(probes, tmp_path, capsys):
    path = write_toml(tmp_path, probes["python"], "gain = 3.0")
    out = tmp_path / "r.csv"
    assert cli.main(["simulate", str(path), "--set", "p.invert=TRUE", "--out", str(out)]) == 0
    capsys.readouterr()
    y = [float(row.split(",")[1]) for row in out.read_text().splitlines()[1:]]
    assert y == [y_expected(3.0, 1.0, True, False, True)] * 3
    for bad, words in [
        ("p.invert=maybe", "'maybe' is not a number, true or false"),
        ("p.invert=1", "true or false"),
    ]:
        code = cli.main(["simulate", str(path), "--set", bad, "--out", str(out)])
        err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
        assert code == 2 and len(err) == 1 and words in err[0] and "invert" in err[0], err


def test_ssv_booleans_are_written_and_read(probes):
    root = ssp.parameter_set("p", fp.VARIABLES, {"invert": True})
    found = {p.get("name"): p[0] for p in root.iter(f"{{{ssp.SSV}}}Parameter")}
    assert found["invert"].tag == f"{{{ssp.SSV}}}Boolean" and found["invert"].attrib == {"value": "true"}
    assert found["enabled"].attrib == {"value": "true"}
    assert ssp.read_parameter_set(ssp.xml_bytes(root)) == {"gain": 2.0, "invert": True, "enabled": True}

    def one(kind: str, text: str) -> bytes:
        return (
            f'<ssv:ParameterSet xmlns:ssv="{ssp.SSV}" version="1.0" name="p"><ssv:Parameters>'
            f'<ssv:Parameter name="invert"><ssv:{kind} value="{text}"/></ssv:Parameter>'
            "</ssv:Parameters></ssv:ParameterSet>"
        ).encode()

    for text, value in (("1", True), ("0", False), ("false", False)):  # xs:boolean's spellings
        assert ssp.read_parameter_set(one("Boolean", text)) == {"invert": value}
    with pytest.raises(ScenarioError, match=r"x.ssv: parameter 'invert' = 'yes' is not a Boolean value"):
        ssp.read_parameter_set(one("Boolean", "yes"), "x.ssv")
    fmu = probes["python"]
    assert ssp._checked({"invert": False}, fmu, "x.ssv") == {"invert": False}
    with pytest.raises(ScenarioError, match=r"'invert' is Boolean in FlagProbe\.fmu, given as Integer"):
        ssp._checked(ssp.read_parameter_set(one("Integer", "1")), fmu, "x.ssv")
    with pytest.raises(ScenarioError, match=r"'gain' is Real in FlagProbe\.fmu, given as Boolean"):
        ssp._checked({"gain": True}, fmu, "x.ssv")
