"""The Examples sections of the model package's docstrings run and give what they show."""

import doctest
import importlib

import pytest

MODULES = ["model.equations", "model.flow_angle_fit", "model.joint_fit", "model.profile_fit", "model.regimes", "model.synthetic",
           "model.velocity_fit"]
"""The model modules that document their API by examples; tests/test_doctests.py runs every package's."""


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} shows no example"
    assert result.failed == 0


def test_public_api_is_keyword_only_after_the_first_argument():
    import inspect

    import model

    for name in ("velocity_profile", "viscous_stress_profile", "volume_fraction_profile", "flow_angle", "fit_profiles_jointly"):
        params = list(inspect.signature(getattr(model, name)).parameters.values())
        assert params[0].kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
        assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params[1:]), name
    for name in ("shear_rate", "flowing_layer_thickness"):
        params = inspect.signature(getattr(model, name)).parameters.values()
        assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in params), name
    fit_params = list(inspect.signature(model.fit_profile).parameters.values())
    assert [p.name for p in fit_params[:3]] == ["z", "v", "v_err"]
    assert all(p.kind is inspect.Parameter.KEYWORD_ONLY for p in fit_params[3:])
    assert list(inspect.signature(model.fit_flow_angle).parameters)[:2] == ["omega", "theta"]
