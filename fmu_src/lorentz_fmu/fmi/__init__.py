"""The FMI seam: variable tables, pythonfmu slaves and the modelDescription completion.

The slave modules import ``pythonfmu`` (bundled by pythonfmu into every FMU) and the
physics through relative imports, so that inside an FMU they use the copy of the
physics bundled in ``resources/``, never a ``lorentz_fmu`` installed on the host.
"""

# The pythonfmu units: model identifier -> slave module of this package. `lorentz-fmu build`
# builds each; scenarios name them. The native build adds ChargedSpacecraft.
SLAVE_MODULES = {
    "LorentzTorque": "lorentz_torque",
    "RigidBodyAttitude": "rigid_body_attitude",
    "EnvironmentTorques": "environment_torques",
    "ChargeController": "charge_controller",
}
MODEL_IDENTIFIERS = tuple(SLAVE_MODULES)
# The SSP packages `lorentz-fmu build` writes (lorentz_fmu.ssp.SYSTEMS): system -> its units'
# model identifiers, in Gauss-Seidel order. Here, so that build.py names them without ssp.py.
SSP_SYSTEMS = {
    "ChargedSpacecraft": ("RigidBodyAttitude", "LorentzTorque"),
    "ChargedSpacecraftEnvironment": ("RigidBodyAttitude", "LorentzTorque", "EnvironmentTorques"),
}
