"""The Bonamy-Mills continuum model of granular surface flows, and its fits.

Bonamy & Mills, "Diphasic non-local model for granular surface flows", EPL
(2003). Equations live in :mod:`model.equations`, one function per equation;
the fit of one velocity profile in :mod:`model.velocity_fit`, the joint fit of
a set of profiles in :mod:`model.joint_fit` and the fit of the flow angle
(Eq. 14) in :mod:`model.flow_angle_fit`; one profile file to its fit record in
:mod:`model.profile_fit`, with the model-free regime fits of
:mod:`model.regimes`; the command line in :mod:`model.cli`.

Everything is dimensionless as in the paper: lengths in grain diameters d,
times in sqrt(d/g), velocities in sqrt(g d), rotation rates in sqrt(g/d) and
angles in radians. Depth z is 0 at the free surface and negative into the bed.
"""

from model.equations import (
    flow_angle,
    finite_lambda_thickness,
    flowing_layer_thickness,
    shear_rate,
    velocity_profile,
    viscous_stress_profile,
    volume_fraction_profile,
)
from model.errors import FitError, ModelError, ParameterError
from model.flow_angle_fit import FlowAngleFit, fit_flow_angle
from model.joint_fit import JointFit, JointProfile, fit_profiles_jointly
from model.profile_fit import FitRows, fit_profile_file, select_fit_rows
from model.regimes import ExponentialRegime, LinearRegime, Regimes, resolved_depths
from model.velocity_fit import ProfileFit, fit_profile

__all__ = [
    "JointFit",
    "FitRows",
    "JointProfile",
    "ExponentialRegime",
    "FitError",
    "FlowAngleFit",
    "LinearRegime",
    "ProfileFit",
    "Regimes",
    "fit_profiles_jointly",
    "fit_flow_angle",
    "fit_profile",
    "fit_profile_file",
    "select_fit_rows",
    "resolved_depths",
    "ModelError",
    "ParameterError",
    "flow_angle",
    "finite_lambda_thickness",
    "flowing_layer_thickness",
    "shear_rate",
    "velocity_profile",
    "viscous_stress_profile",
    "volume_fraction_profile",
]
