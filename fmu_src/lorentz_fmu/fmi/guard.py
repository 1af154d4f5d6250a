"""The FMI 2.0 CS state machine and the checks every entry point makes, for pythonfmu slaves.

pythonfmu 0.7.0 calls the slave's Python methods by name and maps their outcome to a status:
a value (OK), ``do_step`` returning False (Discard), or an exception (fmi2Fatal, after which
its C++ side over-releases the instance's Python objects; :func:`.errors.fail` compensates).
It has no path to fmi2Error. So a refused call here is:

- ``doStep`` (wrong state, bad time or step, bad inputs, non-finite result): Discard, with the
  reason logged; the unit's state is unchanged.
- every other entry point (unknown value reference, wrong type, setting an output or a fixed
  parameter after initialization, a call in the wrong state, a bad FMU state): fmi2Fatal,
  with the reason logged at status Error; nothing of the call is applied, and the instance
  stays intact, so even an importer that goes on calling it is not corrupted.

The standard asks fmi2Error for the second group; the native build answers that. The GUID is
not checked: pythonfmu does not pass it to Python. Standard library only.
"""

import json
import math
import weakref
from enum import IntEnum

from pythonfmu import Boolean, Fmi2Slave, Integer, Real, String
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability

from .errors import fail

STATE_FORMAT = 1  # version of the FMU-state layout; bump when it changes


class Mode(IntEnum):
    """FMI 2.0 CS states (standard, section 4.2.4), as far as a slave can see them."""

    INSTANTIATED = 0
    INITIALIZATION = 1
    STEP_COMPLETE = 2
    STEP_FAILED = 3  # the last doStep was discarded; the state is that of its start
    TERMINATED = 4


class _State(dict):
    """An FMU state as this module issues it: a dict that can be referenced weakly."""

    __slots__ = ("__weakref__",)


def _name(mode: Mode) -> str:
    return mode.name.lower().replace("_", " ")


_KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}


def time_mismatch(t_master: float, t_unit: float) -> bool:
    """True if a communication point is not the unit's own time (to a few ulps of a long run)."""
    return abs(t_master - t_unit) > 1e-9 * max(1.0, abs(t_unit))


class GuardedSlave(Fmi2Slave):
    """A pythonfmu slave whose entry points check the call before any of it is applied.

    Subclasses implement ``_exit_initialization`` (validate, then set up the state; call
    :meth:`refuse` to reject), ``_do_step`` (leave the state unchanged when returning
    False), ``_state`` / ``_apply_state`` and ``_state_errors`` for FMU states, and keep
    their time in ``self._t``.
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._mode = Mode.INSTANTIATED
        self._t = 0.0
        self._issued: weakref.WeakValueDictionary = weakref.WeakValueDictionary()  # id -> state
        self._getter_cache: dict = {}  # (kind, value references) -> getters, checked
        self._setter_cache: dict = {}  # (kind, value references, mode) -> setters, checked

    # --- refusal ------------------------------------------------------------------------
    def refuse(self, call: str, reasons: list[str]) -> None:
        """Log each reason at status Error, then answer fmi2Fatal (see the module's doc)."""
        fail(self, [f"{call}: {r}" for r in reasons])

    def _require(self, call: str, allowed: tuple[Mode, ...]) -> None:
        if self._mode not in allowed:
            names = ", ".join(_name(m) for m in allowed)
            self.refuse(call, [f"not allowed in state '{_name(self._mode)}' (allowed in: {names})"])

    # --- life cycle ---------------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._require("fmi2SetupExperiment", (Mode.INSTANTIATED,))
        bad = []
        if not math.isfinite(start_time):
            bad.append(f"startTime = {start_time!r} s is not finite")
        elif stop_time is not None and not (math.isfinite(stop_time) and stop_time >= start_time):
            bad.append(f"stopTime = {stop_time!r} s must be finite and >= startTime = {start_time!r} s")
        if bad:
            self.refuse("fmi2SetupExperiment", bad)
        self._t = float(start_time)

    def enter_initialization_mode(self):
        self._require("fmi2EnterInitializationMode", (Mode.INSTANTIATED,))
        self._mode = Mode.INITIALIZATION

    def exit_initialization_mode(self):
        self._require("fmi2ExitInitializationMode", (Mode.INITIALIZATION,))
        self._exit_initialization()
        self._mode = Mode.STEP_COMPLETE

    def terminate(self):
        self._require("fmi2Terminate", (Mode.STEP_COMPLETE, Mode.STEP_FAILED))
        self._mode = Mode.TERMINATED

    def do_step(self, current_time, step_size):
        why = self._step_problem(current_time, step_size)
        if why:
            call = f"doStep(t = {current_time!r} s, h = {step_size!r} s)"
            self.log(f"{call} refused: {why}", Fmi2Status.discard)
            return False
        try:
            ok = self._do_step(current_time, step_size)
        except Exception as exc:  # an exception here would be fmi2Fatal: discard instead
            why = f"internal error {exc!r}"
            self.log(f"doStep at t = {current_time!r} s discarded: {why}", Fmi2Status.discard)
            ok = False
        self._mode = Mode.STEP_COMPLETE if ok else Mode.STEP_FAILED
        return ok

    def _step_problem(self, t: float, h: float) -> str:
        """Why doStep(t, h) cannot run ("" if it can)."""
        if self._mode not in (Mode.STEP_COMPLETE, Mode.STEP_FAILED):
            # A discarded step left the state as it was, so the master may retry it.
            return f"not allowed in state '{_name(self._mode)}' (only after initialization)"
        if not (math.isfinite(t) and math.isfinite(h)):
            return "the communication point and step must be finite"
        if h <= 0.0:
            return "the communication step must be positive"
        if time_mismatch(t, self._t):
            return f"the communication point is not the unit's time t = {self._t!r} s"
        return ""

    # --- variables ----------------------------------------------------------------------
    def _lookup(self, call: str, vrs, kind: str) -> list:
        cls, bad = _KINDS[kind], []
        found = []
        for vr in vrs:
            var = self.vars.get(vr)
            if var is None:
                bad.append(f"unknown value reference {vr} (valid: 0 to {len(self.vars) - 1})")
            elif not isinstance(var, cls):
                actual = next(k for k, c in _KINDS.items() if isinstance(var, c))
                bad.append(f"value reference {vr} ({var.name}) is not of type {kind} (it is {actual})")
            else:
                found.append(var)
        if bad:
            self.refuse(call, bad)
        return found

    def _getters(self, call: str, vrs, kind: str) -> list:
        """The getters of ``vrs``, checked once per list of value references (a master asks
        for the same list at every step)."""
        key = (kind, tuple(vrs))
        getters = self._getter_cache.get(key)
        if getters is None:
            getters = [v.getter for v in self._lookup(call, vrs, kind)]
            self._getter_cache[key] = getters
        return getters

    def _get(self, call: str, vrs, kind: str, convert) -> list:
        values = [convert(get()) for get in self._getters(call, vrs, kind)]
        if kind == "Real" and not all(map(math.isfinite, values)):
            variables = self._lookup(call, vrs, kind)
            pairs = zip(variables, values, strict=True)
            bad = [f"{v.name} = {x!r}" for v, x in pairs if not math.isfinite(x)]
            if bad:
                why = self._no_value_reason() or "see the messages before"
                self.refuse(call, [f"no valid value to report for {', '.join(bad)}: {why}"])
        return values

    def _set(self, call: str, vrs, values, kind: str) -> None:
        key = (kind, tuple(vrs), self._mode)
        setters = self._setter_cache.get(key)
        if setters is None:
            setters = self._checked_setters(call, vrs, kind)
            self._setter_cache[key] = setters
        if len(values) != len(setters):
            self.refuse(call, [f"{len(values)} values for {len(setters)} value references"])
        if kind == "Boolean":  # stored as Python bools whatever the wrapper hands over
            values = [bool(v) for v in values]
        for set_, value in zip(setters, values, strict=True):
            set_(value)

    def _checked_setters(self, call: str, vrs, kind: str) -> list:
        """The setters of ``vrs``, if each may be set in the present state (else refused)."""
        variables = self._lookup(call, vrs, kind)
        bad = []
        for var in variables:
            if var.causality in (Fmi2Causality.output, Fmi2Causality.local) or var.setter is None:
                bad.append(f"{var.name} is an {var.causality.name}; it cannot be set")
            elif var.causality == Fmi2Causality.parameter and var.variability == Fmi2Variability.fixed:
                if self._mode not in (Mode.INSTANTIATED, Mode.INITIALIZATION):
                    bad.append(
                        f"{var.name} is a fixed parameter; it can be set only before initialization ends "
                        f"(state '{_name(self._mode)}')"
                    )
            elif self._mode == Mode.TERMINATED:
                bad.append(f"{var.name} cannot be set after fmi2Terminate")
        if bad:
            self.refuse(call, bad)
        return [var.setter for var in variables]

    def get_real(self, vrs):
        return self._get("fmi2GetReal", vrs, "Real", float)

    def get_integer(self, vrs):
        return self._get("fmi2GetInteger", vrs, "Integer", int)

    def get_boolean(self, vrs):
        return self._get("fmi2GetBoolean", vrs, "Boolean", bool)

    def get_string(self, vrs):
        return self._get("fmi2GetString", vrs, "String", str)

    def set_real(self, vrs, values):
        self._set("fmi2SetReal", vrs, values, "Real")

    def set_integer(self, vrs, values):
        self._set("fmi2SetInteger", vrs, values, "Integer")

    def set_boolean(self, vrs, values):
        self._set("fmi2SetBoolean", vrs, values, "Boolean")

    def set_string(self, vrs, values):
        self._set("fmi2SetString", vrs, values, "String")

    # --- FMU state ----------------------------------------------------------------------
    def _get_fmu_state(self):
        state = _State(kind=type(self).__name__, format=STATE_FORMAT, mode=int(self._mode), **self._state())
        self._issued[id(state)] = state  # weakly: the entry goes when the importer frees it
        return state

    def _set_fmu_state(self, state):
        # A state this instance issued (the importer cannot change it) needs no validation: a
        # master rolls back every step. Anything else, deserialized bytes included, is checked.
        if self._issued.get(id(state)) is not state:
            self._check_state("fmi2SetFMUstate", state)
        self._apply_state(state)
        self._mode = Mode(state["mode"])

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data) -> dict:
        # pythonfmu calls this on the class, with no instance to log through or to keep alive
        # across an exception; so bad bytes become a state that fmi2SetFMUstate refuses.
        try:
            state = json.loads(bytes(data).decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            return {"kind": None, "unreadable": f"the bytes are not a serialized FMU state ({exc})"}
        return state

    def _check_state(self, call: str, state) -> None:
        kind = type(self).__name__
        if not isinstance(state, dict):
            self.refuse(call, [f"the FMU state is a {type(state).__name__}, not a {kind} state"])
        if "unreadable" in state:
            self.refuse(call, [str(state["unreadable"])])
        if state.get("kind") != kind:
            self.refuse(call, [f"the FMU state is of unit kind {state.get('kind')!r}, not {kind!r}"])
        if state.get("format") != STATE_FORMAT:
            self.refuse(call, [f"the FMU state has format {state.get('format')!r}, not {STATE_FORMAT}"])
        mode = state.get("mode")
        errors = [] if type(mode) is int and mode in set(Mode) else [f"mode {mode!r} is not an FMI state"]
        expected = {"kind", "format", "mode", *self._state()}
        if set(state) != expected:
            errors.append(f"keys {sorted(set(state) ^ expected)} are unknown or missing")
        else:
            errors += self._state_errors(state)
        if errors:
            self.refuse(call, errors)

    # --- for subclasses -----------------------------------------------------------------
    def _set_start_values(self, variables) -> None:
        """Every parameter and input of ``variables`` (a unit's table) at its start value."""
        for v in variables:
            if v.causality != "output":
                setattr(self, v.name, v.start)

    def _lazy_getter(self, name: str):
        """The getter of ``name``: an attribute, or an output of ``self._values`` that
        ``self._evaluate()`` refreshes first when ``self._dirty`` (outputs evaluated when read)."""
        if name not in self._values:
            return lambda: getattr(self, name)

        def get() -> float:
            if self._dirty:
                self._evaluate()
            return self._values[name]

        return get

    def _exit_initialization(self) -> None:
        raise NotImplementedError

    def _do_step(self, current_time: float, step_size: float) -> bool:
        raise NotImplementedError

    def _state(self) -> dict:
        raise NotImplementedError

    def _no_value_reason(self) -> str:
        """Why an output has no valid value ("" if unknown)."""
        return ""

    def _apply_state(self, state: dict) -> None:
        raise NotImplementedError

    def _state_errors(self, state: dict) -> list[str]:
        raise NotImplementedError


def state_value_ok(x, vtype: str) -> bool:
    """True if ``x`` is a valid stored value of a variable of FMI type ``vtype`` (a Boolean is
    a bool, nothing else; a number is finite and not a bool)."""
    if vtype == "Boolean":
        return type(x) is bool
    return finite_number(x, integer=vtype == "Integer")


def finite_number(x, integer: bool = False) -> bool:
    """True for a finite float or int (an int where ``integer``); bools are not numbers here."""
    if type(x) is bool:
        return False
    if integer:
        return type(x) is int
    return type(x) in (int, float) and math.isfinite(x)


def vars_errors(values, variables, names) -> list[str]:
    """Messages for a state's ``vars`` record: exactly ``names``, each a finite number of its
    type (a Boolean: true or false)."""
    if not isinstance(values, dict):
        return ["vars is not a record of variable values"]
    if set(values) != set(names):
        return [f"vars has unknown or missing variables {sorted(set(values) ^ set(names))}"]
    types = {v.name: v.type for v in variables}
    return [
        f"variable {n} = {values[n]!r} is not a {'' if types[n] == 'Boolean' else 'finite '}{types[n]}"
        for n in names
        if not state_value_ok(values[n], types[n])
    ]
