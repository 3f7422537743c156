"""Tests of the package surface: version, exports, typed marker, error hierarchy, validation."""

import importlib.resources

import numpy as np
import pytest

import redundancy as rd
from redundancy import _validation as v
from redundancy import errors


def test_version_and_sorted_all():
    assert isinstance(rd.__version__, str) and rd.__version__.count(".") == 2
    assert list(rd.__all__) == sorted(rd.__all__)
    for name in rd.__all__:
        assert hasattr(rd, name), name


def test_py_typed_marker_ships():
    assert importlib.resources.files("redundancy").joinpath("py.typed").is_file()


@pytest.mark.parametrize(
    "cls, builtin",
    [
        (errors.InvalidInputError, ValueError),
        (errors.UnknownOptionError, TypeError),
        (errors.UnknownChoiceError, ValueError),
        (errors.UnreachableError, ValueError),
        (errors.OutsideWorkspaceError, ValueError),
        (errors.NotConvergedError, RuntimeError),
        (errors.IntegrationError, RuntimeError),
    ],
)
def test_error_hierarchy(cls, builtin):
    assert issubclass(cls, errors.RedundancyError)
    assert issubclass(cls, builtin)


def test_unknown_option_lists_valid():
    with pytest.raises(rd.UnknownOptionError) as info:
        v.check_options("resolve", {"gain": 1, "dampng": 2}, ["gain", "damping"])
    assert info.value.unknown == ["dampng"]
    assert "damping" in str(info.value)


def test_unknown_choice_lists_choices_and_hint():
    with pytest.raises(rd.UnknownChoiceError) as info:
        v.check_choice("backend", "gurobi", ["daqp", "osqp"], hint="pip install x")
    text = str(info.value)
    assert "daqp, osqp" in text and "pip install x" in text
    assert v.check_choice("backend", "daqp", ["daqp"]) == "daqp"


def test_scalar_checks():
    assert v.as_scalar("dt", 0.01, positive=True) == 0.01
    for bad in (0.0, -1.0, float("nan"), "x"):
        with pytest.raises(rd.InvalidInputError, match="dt"):
            v.as_scalar("dt", bad, positive=True)
    with pytest.raises(rd.InvalidInputError, match="<= 1"):
        v.as_scalar("u", 2.0, high=1.0)


def test_matrix_and_bounds_checks():
    assert v.as_matrix("J", np.ones((2, 3)), (2, None)).shape == (2, 3)
    with pytest.raises(rd.InvalidInputError, match=r"\(2, 'any'\)"):
        v.as_matrix("J", np.ones((3, 3)), (2, None))
    with pytest.raises(rd.InvalidInputError, match="exceeds"):
        v.check_bounds("limits", np.array([0.0, 2.0]), np.array([1.0, 1.0]))
