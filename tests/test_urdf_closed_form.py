"""Closed forms found in URDFs (robots.urdf_closed_form): SRS, UR and OPW arms written as URDFs.

Fixtures (kinematics copied, sources named in each file): Drake's KUKA iiwa 14 (SRS), the
ROS-Industrial UR5 (UR-type), ABB IRB 2400 and KUKA KR 6 R700 sixx (OPW).  Oracle: pinocchio's
forward kinematics of the same URDF file, independent of the fit; seeded random IK round trips in
the URDF's own joint values; a URDF the fitter half-recognises falls back to numerical, saying so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import cli
import robots

FIXTURES = Path(__file__).parent / "fixtures"
CASES = [
    ("iiwa14.urdf", "iiwa_link_ee_kuka", "srs"),
    ("ur5.urdf", "tool0", "ur"),
    ("irb2400.urdf", "tool0", "opw"),
    ("kr6r700sixx.urdf", "tool0", "opw"),
]


def _toml(tmp_path: Path, urdf: str, frame: str, extra: str = "") -> Path:
    (tmp_path / urdf).write_text((FIXTURES / urdf).read_text())
    p = tmp_path / "robot.toml"
    p.write_text(f'kind = "urdf"\nurdf = "{urdf}"\ntcp_frame = "{frame}"\n{extra}')
    return p


def _pinocchio_fk(urdf: Path, frame: str, q: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    fid = model.getFrameId(frame)
    out = np.empty((len(q), 4, 4))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = data.oMf[fid].homogeneous
    return out


def _urdf_values(robot, n: int, seed: int) -> np.ndarray:
    conv = robot.joint_convention
    lo, hi = conv.to_controller(robot.lower), conv.to_controller(robot.upper)
    rng = np.random.default_rng(seed)
    return rng.uniform(np.minimum(lo, hi), np.maximum(lo, hi), (n, robot.dof))


@pytest.mark.parametrize("urdf, frame, family", CASES, ids=[c[0] for c in CASES])
def test_found_proven_and_equal_to_pinocchio(tmp_path, urdf, frame, family):
    robot = robots.load(_toml(tmp_path, urdf, frame))
    assert robot.solver.startswith(f"closed form ({family}) found in the URDF")
    assert not hasattr(robot.arm, "pinocchio_model")  # the closed form, not the DLS arm
    q_u = _urdf_values(robot, 10_000, seed=16)
    T = robot.fk(robot.joint_convention.to_family(q_u))
    assert np.abs(T - _pinocchio_fk(tmp_path / urdf, frame, q_u)).max() <= 1e-9


@pytest.mark.parametrize("urdf, frame, family", CASES, ids=[c[0] for c in CASES])
def test_ik_round_trip_in_the_urdfs_joint_values(tmp_path, urdf, frame, family):
    robot = robots.load(_toml(tmp_path, urdf, frame))
    conv = robot.joint_convention
    q_u = _urdf_values(robot, 2000, seed=3)
    q_f = conv.to_family(q_u)
    T = robot.fk(q_f)
    sols = robot.ik_all(T, robot.redundancy_of(q_f))
    row = conv.to_controller(sols[np.arange(len(q_u)), robot.branch_of(q_f)])
    assert not np.isnan(row).any()
    assert np.abs(np.mod(row - q_u + np.pi, 2 * np.pi) - np.pi).max() <= 1e-8
    ok = ~np.isnan(sols).any(-1)
    T_urdf = _pinocchio_fk(tmp_path / urdf, frame, conv.to_controller(sols[ok][:300]))
    idx = np.nonzero(ok)[0][:300]
    assert np.abs(T_urdf - T[idx]).max() <= 1e-9


def test_file_signs_compose_with_the_fit(tmp_path):
    """joint_signs in the TOML act on top of the URDF's joint values."""
    robot = robots.load(
        _toml(tmp_path, "irb2400.urdf", "tool0", "joint_signs = [-1, 1, 1, 1, 1, -1]\n")
    )
    q_c = _urdf_values(robot, 500, seed=5)
    q_u = q_c * np.array([-1, 1, 1, 1, 1, -1])
    T = robot.fk(robot.joint_convention.to_family(q_c))
    assert np.abs(T - _pinocchio_fk(tmp_path / "irb2400.urdf", "tool0", q_u)).max() <= 1e-9


def test_half_recognised_urdf_falls_back_to_numerical(tmp_path, capsys):
    """Joint 5 moved 1 mm off the forearm axis: no spherical wrist, so no OPW arm; the loader
    says so and solves numerically (still the URDF's kinematics)."""
    text = (FIXTURES / "irb2400.urdf").read_text()
    bent = text.replace('xyz="0.497 0 0"', 'xyz="0.497 0.001 0"')
    assert bent != text
    (tmp_path / "irb2400.urdf").write_text(bent)
    p = tmp_path / "robot.toml"
    p.write_text('kind = "urdf"\nurdf = "irb2400.urdf"\ntcp_frame = "tool0"\n')
    robot = robots.load(p)
    assert robot.solver.startswith("numerical")
    assert "opw: no axes 4, 5, 6 meeting in one point" in robot.solver
    assert hasattr(robot.arm, "pinocchio_model")
    q = _urdf_values(robot, 20, seed=1)
    assert np.abs(robot.fk(q) - _pinocchio_fk(tmp_path / "irb2400.urdf", "tool0", q)).max() < 1e-12
    assert cli.main(["fk", "--robot", str(p), *["10"] * 6]) == 0
    assert "kinematics: numerical" in capsys.readouterr().out


def test_plan_report_says_which(tmp_path):
    """The IRB 2400 URDF plans with its closed form, and report.json says so."""
    from planner.path import SprayPath, make_stroke
    from planner.pipeline import PlanOptions, plan

    robot = robots.load(_toml(tmp_path, "irb2400.urdf", "tool0"))
    line = SprayPath((make_stroke([[1.0, -0.15, 0.6], [1.0, 0.15, 0.6]], (0, 0, -1.0)),), "l")
    result = plan(line, robot, PlanOptions(speed=0.2))
    assert result.feasible, result.report["failure"]
    assert result.report["ik_solver"].startswith("closed form (opw) found in the URDF")
    assert result.report["max_tcp_deviation_mm"] <= 0.01
