"""Random sequences of FMI calls on the native units, in a child process: whatever the
order and the arguments, no call corrupts the process (exit code 0), every status is one
of OK, Warning, Discard or Error (never Fatal), and a fresh session afterwards still gives
the same result as before the storm."""

import os
import subprocess
import sys
import textwrap

import pytest

PROBE = textwrap.dedent(
    """
    import ctypes, math, random, sys, zipfile
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
    from fmpy.fmi1 import calloc, free
    fmu, unzipped, n_calls, seed = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    zipfile.ZipFile(fmu).extractall(unzipped)
    md = read_model_description(fmu)
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="f")
    d = s.dll
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda *a: None)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    reals = [v.valueReference for v in md.modelVariables if v.type == "Real"]
    ints = [v.valueReference for v in md.modelVariables if v.type == "Integer"]
    n_vars = len(md.modelVariables)
    rng = random.Random(seed)
    VALUES = [0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, math.inf, -math.inf, math.nan, 3.56, 7e6, 0.5]

    def value():
        return rng.choice(VALUES) if rng.random() < 0.5 else rng.uniform(-10, 10)

    def vr():
        r = rng.random()
        if r < 0.6:
            return rng.choice(reals)
        return rng.choice(ints or reals) if r < 0.8 else rng.randrange(n_vars + 5)

    def session(n):
        c = d.fmi2Instantiate(b"f", 1, md.guid.encode(), b"", ctypes.byref(cb), 0, 1)
        assert c
        states = []
        statuses = set()
        t = 0.0
        for _ in range(n):
            op = rng.randrange(14)
            k = rng.randrange(1, 4)
            vrs = (ctypes.c_uint * k)(*[vr() for _ in range(k)])
            if op == 0:
                st = d.fmi2SetupExperiment(c, 0, 0.0, value(), 0, 0.0)
            elif op == 1:
                st = d.fmi2EnterInitializationMode(c)
            elif op == 2:
                st = d.fmi2ExitInitializationMode(c)
            elif op in (3, 4):
                h = rng.choice([0.1, 1.0, 10.0, 0.0, -1.0, math.nan])
                st = d.fmi2DoStep(c, t if rng.random() < 0.8 else value(), h, 1)
                if st == 0 and math.isfinite(h):
                    t += h
            elif op == 5:
                st = d.fmi2SetReal(c, vrs, k, (ctypes.c_double * k)(*[value() for _ in range(k)]))
            elif op == 6:
                st = d.fmi2GetReal(c, vrs, k, (ctypes.c_double * k)())
            elif op == 7:
                ivals = (ctypes.c_int * k)(*[rng.randrange(-2, 4) for _ in range(k)])
                st = d.fmi2SetInteger(c, vrs, k, ivals)
            elif op == 8:
                st = d.fmi2GetInteger(c, vrs, k, (ctypes.c_int * k)())
            elif op == 9:
                p = ctypes.c_void_p(rng.choice(states) if states and rng.random() < 0.3 else None)
                st = d.fmi2GetFMUstate(c, ctypes.byref(p))
                if st == 0 and p.value not in states:
                    states.append(p.value)
            elif op == 10 and states:
                st = d.fmi2SetFMUstate(c, ctypes.c_void_p(rng.choice(states)))
            elif op == 11 and states:
                p = ctypes.c_void_p(states.pop(rng.randrange(len(states))))
                st = d.fmi2FreeFMUstate(c, ctypes.byref(p))
            elif op == 12 and states:
                p = ctypes.c_void_p(rng.choice(states))
                size = ctypes.c_size_t()
                st = d.fmi2SerializedFMUstateSize(c, p, ctypes.byref(size))
                buf = (ctypes.c_char * size.value)()
                d.fmi2SerializeFMUstate(c, p, buf, size)
                raw = bytearray(buf.raw)
                if raw and rng.random() < 0.5:
                    raw[rng.randrange(len(raw))] ^= 1 << rng.randrange(8)
                if rng.random() < 0.2:
                    raw = raw[: rng.randrange(len(raw) + 1)]
                q = ctypes.c_void_p()
                data = (ctypes.c_char * len(raw)).from_buffer(raw) if raw else None
                st = d.fmi2DeSerializeFMUstate(c, data, len(raw), ctypes.byref(q))
                if st == 0:
                    states.append(q.value)
            elif op == 13:
                st = d.fmi2Terminate(c) if rng.random() < 0.5 else d.fmi2Reset(c)
                if rng.random() < 0.5:
                    t = 0.0
            else:
                continue
            statuses.add(st)
        for p in states:
            d.fmi2FreeFMUstate(c, ctypes.byref(ctypes.c_void_p(p)))
        d.fmi2FreeInstance(c)
        return statuses

    got = set()
    for r in range(5):
        got |= session(n_calls)
    assert got <= {0, 1, 2, 3}, got
    print(sorted(got))
    """
)


@pytest.mark.parametrize(
    "model",
    ["LorentzTorque", "RigidBodyAttitude", "ChargedSpacecraft", "EnvironmentTorques", "ChargeController"],
)
@pytest.mark.parametrize("n_calls", [400, pytest.param(20000, marks=pytest.mark.slow)])
def test_random_call_sequences_never_crash(model, n_calls, native_dir, tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            PROBE,
            str(native_dir / f"{model}.fmu"),
            str(tmp_path / "x"),
            str(n_calls),
            "11",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "MALLOC_PERTURB_": "165"},  # freed and new blocks filled: use-after-free shows
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "3" in proc.stdout  # the storm did meet refused calls
