"""Joint conventions (robots.joint_convention): the controller's signs, offsets and names.

Oracle: Drake's KUKA LBR iiwa 14 URDF (kinematics copied into tests/fixtures/iiwa14.urdf, source
named there) through pinocchio's URDF parser, against the SRS family written with one sign key
(joint 4 turns the other way); the conversions' algebra on seeded random values; bad input.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cli
from robots.errors import RobotDescriptionError
from robots.joint_convention import JointConvention
from robots.loader import from_dict, load

FIXTURE = Path(__file__).parent / "fixtures" / "iiwa14.urdf"
# Drake iiwa14_no_collision.urdf: joint origins along the chain give the SRS lengths (m):
# l_bs = 0.1575 + 0.2025, l_se = 0.2045 + 0.2155, l_ew = 0.1845 + 0.2155, l_wt = 0.081 + 0.045.
IIWA = """
name = "iiwa14"
kind = "srs"
l_bs = 0.36
l_se = 0.42
l_ew = 0.40
l_wt = 0.126
joint_signs = [1, 1, 1, -1, 1, 1, 1]
joint_names = ["iiwa_joint_1", "iiwa_joint_2", "iiwa_joint_3", "iiwa_joint_4", "iiwa_joint_5", "iiwa_joint_6", "iiwa_joint_7"]
lower = [-2.96705972839, -2.09439510239, -2.96705972839, -2.09439510239, -2.96705972839, -2.09439510239, -3.05432619099]
upper = [ 2.96705972839,  2.09439510239,  2.96705972839,  2.09439510239,  2.96705972839,  2.09439510239,  3.05432619099]
"""


@pytest.fixture(scope="module")
def iiwa_toml(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("iiwa") / "iiwa14.toml"
    p.write_text(IIWA)
    return p


def _urdf_fk(q: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(FIXTURE))
    data = model.createData()
    fid = model.getFrameId("iiwa_link_ee_kuka")
    out = np.empty((len(q), 4, 4))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = data.oMf[fid].homogeneous
    return out


def test_iiwa_with_one_sign_key_reproduces_drakes_urdf(iiwa_toml):
    robot = load(iiwa_toml)
    conv = robot.joint_convention
    rng = np.random.default_rng(14)
    lo_c, hi_c = conv.to_controller(robot.lower), conv.to_controller(robot.upper)
    q_c = rng.uniform(np.minimum(lo_c, hi_c), np.maximum(lo_c, hi_c), (10_000, 7))
    T_srs = robot.fk(conv.to_family(q_c))
    T_urdf = _urdf_fk(q_c)
    assert np.abs(T_srs - T_urdf).max() <= 1e-12
    # without the sign key the same values are another pose: the key is what makes it agree
    plain = from_dict({k: v for k, v in _toml(IIWA).items() if k != "joint_signs"})
    assert np.abs(plain.fk(q_c) - T_urdf).max() > 0.1


def _toml(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)


def test_limits_are_the_controllers_and_ik_round_trips_in_them(iiwa_toml):
    robot = load(iiwa_toml)
    # joint 4's limits are symmetric, so the family's are the same; an offset moves them
    d = _toml(IIWA) | {"joint_offsets": [0, 0, 0, 0.5, 0, 0, 0]}
    moved = from_dict(d)
    np.testing.assert_allclose(moved.lower[3], -2.09439510239 - 0.5)
    np.testing.assert_allclose(moved.upper[3], 2.09439510239 - 0.5)
    rng = np.random.default_rng(1)
    q = rng.uniform(robot.lower, robot.upper, (2000, 7))
    sols = robot.ik_all(robot.fk(q), robot.redundancy_of(q))
    q_c = robot.joint_convention.to_controller(sols)
    ok = ~np.isnan(q_c).any(-1)
    lo, hi = np.array(_toml(IIWA)["lower"]), np.array(_toml(IIWA)["upper"])
    assert np.all((q_c[ok] >= lo - 1e-12) & (q_c[ok] <= hi + 1e-12))


def test_conversions_invert_each_other():
    rng = np.random.default_rng(3)
    signs = rng.choice([-1.0, 1.0], 7)
    conv = JointConvention(signs, rng.uniform(-3, 3, 7))
    q = rng.uniform(-4, 4, (100, 7))
    np.testing.assert_allclose(conv.to_family(conv.to_controller(q)), q, atol=1e-14)
    np.testing.assert_array_equal(conv.rates(conv.rates(q)), q)
    lo, hi = conv.limits_to_family(-np.ones(7), 2 * np.ones(7))
    assert np.all(lo < hi)
    assert not conv.is_identity and JointConvention.identity(3).is_identity


def test_a_negative_sign_never_writes_minus_zero():
    """A sign of -1 on a joint at zero (or with no offset) gives +0.0, not -0.0, which the
    trajectory CSV and the ROS 2 YAML would print as "-0.0"."""
    conv = JointConvention(np.array([-1.0, 1.0, -1.0]), np.zeros(3))
    zeros = np.zeros((4, 3))
    for out in (conv.to_controller(zeros), conv.to_family(zeros), conv.rates(zeros)):
        assert np.array_equal(out, zeros) and not np.signbit(out).any()
    assert f"{conv.to_controller(zeros)[0, 0]:.6f}" == "0.000000"


def test_fk_command_takes_the_controllers_values(iiwa_toml, capsys):
    q_deg = [10.0, 20.0, -30.0, 40.0, 15.0, -25.0, 5.0]
    assert cli.main(["fk", "--robot", str(iiwa_toml), *map(str, q_deg)]) == 0
    out = capsys.readouterr().out
    xyz = [float(v) for v in out.split("TCP position [mm]:")[1].split()[:3]]
    T = _urdf_fk(np.radians([q_deg]))[0]
    np.testing.assert_allclose(xyz, T[:3, 3] * 1000.0, atol=1e-3)


@pytest.mark.parametrize(
    "line, key",
    [
        ("joint_signs = [1, 1, 1, 0.5, 1, 1, 1]", "joint_signs"),
        ("joint_signs = [1, 1, 1, -1, 1, 1]", "joint_signs"),
        ("joint_offsets = [0, 0, nan, 0, 0, 0, 0]", "joint_offsets"),
        ("joint_offsets = [0, 0, inf, 0, 0, 0, 0]", "joint_offsets"),
        ('joint_names = ["a", "a", "b", "c", "d", "e", "f"]', "joint_names"),
    ],
)
def test_bad_convention_exits_2_naming_the_key(tmp_path, capsys, line, key):
    text = "\n".join(ln for ln in IIWA.splitlines() if not ln.startswith(key.split("=")[0].strip()))
    p = tmp_path / "bad.toml"
    p.write_text(line + "\n" + text)
    assert cli.main(["fk", "--robot", str(p), *["0"] * 7]) == 2
    err = capsys.readouterr().err
    assert key in err and "bad.toml" in err and "Traceback" not in err
    with pytest.raises(RobotDescriptionError, match=key):
        load(p)
