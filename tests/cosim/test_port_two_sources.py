"""Several torque sources on the attitude unit (issue 13): its second N-frame port MX2..MZ2
with the rate inputs dMX2dt..dMZ2dt, and the coupling schemes' ramps over every connected
source. Both electric torque models are linear in the charge Q, so two LorentzTorque units
with Q1 on MX and Q2 on MX2 must give the run of one unit with Q1 + Q2 on MX, and the
monolithic reference with the summed torque."""

import pytest
from fmpy import read_model_description
from lorentz_fmu.cosim import FmuInstance
from lorentz_fmu.cosim.connections import resolve
from lorentz_fmu.cosim.schemes import make_scheme
from lorentz_fmu.fmi import rigid_body_attitude as rba
from lorentz_fmu.verification.accuracy import state_row, torque_effect_error
from port_sources import Q1, Q2, SECOND_PORT, SPLIT_TOL, monolithic, split_run, summed_run, two_sources


def test_the_second_port_is_appended_and_keeps_every_value_reference(attitude_fmu):
    names = [v.name for v in rba.VARIABLES]
    assert names[-len(SECOND_PORT) :] == list(SECOND_PORT)
    md = {v.name: v for v in read_model_description(str(attitude_fmu)).modelVariables}
    assert [md[n].valueReference for n in names] == list(range(len(names)))  # reference = index
    for n in SECOND_PORT:
        assert md[n].causality == "input" and md[n].unit == ("N.m" if n.startswith("M") else "N.m/s")
        assert md[n].start in ("0.0", 0.0)


def test_every_connected_source_gets_a_rate_input(attitude_fmu, torque_fmu):
    with FmuInstance(attitude_fmu, "attitude") as a, FmuInstance(torque_fmu, "t1") as t1:
        with FmuInstance(torque_fmu, "t2") as t2:
            instances = {"attitude": a, "t1": t1, "t2": t2}
            for name in ("extrapolate", "predictor-corrector"):
                (ramp,) = make_scheme(name, instances, resolve(instances, two_sources())).ramps
                assert ramp.instance is a
                assert list(ramp.rates.names) == ["dMXdt", "dMYdt", "dMZdt", "dMX2dt", "dMY2dt", "dMZ2dt"]


# the charge-moment model in the slow set (4 s): the default run checks the report's model
@pytest.mark.parametrize("model", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_two_torque_units_on_both_ports_equal_one_with_the_summed_charge(attitude_fmu, torque_fmu, model):
    free = monolithic(model, 0.0)
    reference = monolithic(model, Q1 + Q2)
    first_only = monolithic(model, Q1)
    errors = {}
    for scheme in ("hold", "extrapolate", "predictor-corrector"):
        split = state_row(split_run(attitude_fmu, torque_fmu, model, scheme=scheme))
        summed = state_row(summed_run(attitude_fmu, torque_fmu, model, scheme=scheme))
        assert torque_effect_error(split, summed, free) < SPLIT_TOL, scheme
        errors[scheme] = torque_effect_error(split, reference, free)
        # the second port acts: without it the body would follow the first charge alone
        assert torque_effect_error(split, first_only, free) > 0.5
    print({k: f"{v:.3g}" for k, v in errors.items()})
    # The schemes differ by far more than SPLIT_TOL, so a scheme that held the second port
    # (no ramp on MX2) while ramping the first could not pass the comparison above.
    assert errors["predictor-corrector"] < 0.3 * errors["hold"]
    # MODEL.md's table: 4.5% at 0.5 s, 0.22% at 0.1 s over 300 s (predictor-corrector, N frame)
    assert errors["predictor-corrector"] < 0.02
