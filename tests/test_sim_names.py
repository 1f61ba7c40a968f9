"""planner.sim's light names and its lazy package: the command line's choices come from
:mod:`planner.sim.names` (no numerics imported), which must list the registries' keys; every
name of ``planner.sim`` still resolves, to the object its module defines."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import planner.sim as sim
from planner.sim.controller_setup import CONTROLLERS
from planner.sim.names import CONTROLLER_NAMES, PLANT_NAMES
from planner.sim.options import VerifyOptions
from planner.sim.plant_setup import PLANTS
from robots.errors import InputError


def test_names_are_the_registries_keys_in_order() -> None:
    assert CONTROLLER_NAMES == tuple(CONTROLLERS)
    assert PLANT_NAMES == tuple(PLANTS)


def test_every_name_of_the_package_is_its_modules_object() -> None:
    for name in sim.__all__:
        module = importlib.import_module(sim._EXPORTS[name])
        assert getattr(sim, name) is getattr(module, name), name
    assert set(sim.__all__) == set(sim._EXPORTS)
    assert set(sim.__all__) <= set(dir(sim))


def test_type_checking_imports_name_the_same_modules() -> None:
    """The ``if TYPE_CHECKING:`` block (read by type checkers and tests/test_architecture.py)
    and ``_EXPORTS`` (used at run time) say the same: name -> module."""
    tree = ast.parse(Path(sim.__file__).read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If))
    found = {a.name: node.module for node in block.body for a in node.names}
    assert found == sim._EXPORTS


def test_unknown_names_and_submodules() -> None:
    with pytest.raises(AttributeError, match="no_such_name"):
        sim.no_such_name  # noqa: B018
    assert sim.plants is importlib.import_module("planner.sim.plants")
    from planner.sim import Verification, simulate_references  # noqa: F401


@pytest.mark.parametrize(
    ("fields", "where"), [({"controller": "lqr"}, "controller"), ({"plant": "rope"}, "plant")]
)
def test_options_refuse_names_outside_the_registries(fields, where) -> None:
    with pytest.raises(InputError, match="expected one of") as err:
        VerifyOptions(**fields)
    assert err.value.where == where
    assert str(CONTROLLER_NAMES if where == "controller" else PLANT_NAMES) in str(err.value)
