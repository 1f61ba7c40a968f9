"""``cli.py coat``, ``plan --coat``, ``coat calibrate`` and the job keys: files written (all or
nothing), exit codes 0/1/2 and one-line errors that name the file and key."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import cli
from planner import EXAMPLES_DIR
from planner.coat import GunParameters, optimal_pitch
from planner.io.gun_file import read_gun
from planner.io.job import read_job

#: A small raster a quick plan covers: a 200 x 100 mm plate under the suspended arm (the job
#: file ``tests/seeds/coat_job.toml``).
JOB = (Path(__file__).resolve().parent / "seeds" / "coat_job.toml").read_text()


@pytest.fixture(scope="module")
def planned(tmp_path_factory) -> tuple[Path, Path]:
    """(job, plan dir) planned once with --coat and the MDC tracking simulation."""
    d = tmp_path_factory.mktemp("coat")
    job = d / "job.toml"
    job.write_text(JOB)
    out = d / "plan"
    code = cli.main(["plan", str(job), "-o", str(out), "--coat", "--verify", "mdc"])
    assert code == 0
    return job, out


def test_auto_spacing_is_the_uniform_pitch(planned) -> None:
    job, _ = planned
    path = read_job(job).path
    ys = sorted({float(s.points[0, 1]) for s in path.strokes})
    pitch = optimal_pitch(GunParameters(flow_rate=100e-6 / 60.0))
    np.testing.assert_allclose(np.diff(ys), pitch, rtol=1e-9)


def test_plan_coat_puts_statistics_in_the_report(planned) -> None:
    _, out = planned
    rep = json.loads((out / "report.json").read_text())
    st = rep["coat"]["statistics"]
    assert st["min_um"] <= st["mean_um"] <= st["max_um"]
    assert 0.0 <= st["in_band_share"] <= 1.0
    assert rep["coat"]["landed_share"] == pytest.approx(1.0, abs=0.01)  # the plate catches it
    assert (out / "coat_map.png").stat().st_size > 10_000


def test_coat_from_plan_and_from_tracking(planned, capsys) -> None:
    job, out = planned
    assert cli.main(["coat", str(out), "--job", str(job)]) == 0
    assert cli.main(["coat", str(out), "--job", str(job), "--from", "tracking"]) == 0
    plan_rep = json.loads((out / "coat" / "coat.json").read_text())
    track_rep = json.loads((out / "verify" / "coat" / "coat.json").read_text())
    assert plan_rep["source"] == "plan" and track_rep["source"] == "tracking (mdc)"
    for name in ("thickness.ply", "thickness.csv", "coat.json", "coat_map.png", "coat.html"):
        assert (out / "coat" / name).is_file()
    # the same paint, another motion: the volumes agree, the film moves by what tracking does
    assert track_rep["deposited_solids_ml"] == pytest.approx(
        plan_rep["deposited_solids_ml"], rel=0.01
    )
    mean_p, mean_t = plan_rep["statistics"]["mean_um"], track_rep["statistics"]["mean_um"]
    assert mean_t == pytest.approx(mean_p, rel=0.05)
    assert plan_rep["probes"][0]["name"] == "centre"
    csv = (out / "coat" / "thickness.csv").read_text().splitlines()
    assert csv[1] == "x_mm,y_mm,z_mm,nx,ny,nz,area_mm2,thickness_um"
    ply = (out / "coat" / "thickness.ply").read_text()
    assert "property float thickness_um" in ply
    assert "mean_um" in capsys.readouterr().out


def test_calibrate_the_bundled_stripe(tmp_path, capsys) -> None:
    gun_out = tmp_path / "gun.toml"
    code = cli.main(["coat", "calibrate", str(EXAMPLES_DIR / "stripe.csv"), "-o", str(gun_out)])
    assert code == 0
    rep = json.loads(capsys.readouterr().out.split("\nwrote")[0])
    assert rep["relative_rms"] < 0.02  # 1 % gauge noise on the synthetic stripe
    fitted, made = read_gun(gun_out), read_gun(EXAMPLES_DIR / "gun.toml")
    assert fitted.flow_rate == pytest.approx(made.flow_rate, rel=0.02)
    assert fitted.model.sigma_major == pytest.approx(made.model.sigma_major, rel=0.02)


# ----------------------------------------------------------------------------- bad input
def _stripe(path: Path, rows: list[tuple[float, float]]) -> Path:
    body = "\n".join(f"{y},{t}" for y, t in rows)
    path.write_text(f"# speed_mm_s = 200\n# standoff_mm = 200\noffset_mm,thickness_um\n{body}\n")
    return path


def _nothing(out: Path) -> None:
    assert not out.exists() or not any(out.iterdir())


def test_bad_stripes_exit_2(tmp_path, capsys) -> None:
    few = _stripe(tmp_path / "few.csv", [(-10, 1.0), (0, 3.0), (10, 1.0), (20, 0.5)])
    zero = _stripe(
        tmp_path / "zero.csv", [(y, 0.0 if y == 20 else 1.0) for y in range(-20, 30, 10)]
    )
    for bad in (few, zero):
        out = tmp_path / f"{bad.stem}.toml"
        assert cli.main(["coat", "calibrate", str(bad), "-o", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and str(bad) in err and "thickness_um" in err
        assert not out.exists()


def test_bad_target_exits_2(planned, tmp_path, capsys) -> None:
    job, out = planned
    dest = tmp_path / "c"
    code = cli.main(["coat", str(out), "--job", str(job), "--target", "40,35", "-o", str(dest)])
    assert code == 2
    err = capsys.readouterr().err
    assert "--target" in err and "Traceback" not in err
    _nothing(dest)
    bad_job = tmp_path / "job.toml"
    bad_job.write_text(JOB.replace("target_um = [35.0, 40.0]", "target_um = [40.0, 40.0]"))
    assert cli.main(["coat", str(out), "--job", str(bad_job), "-o", str(dest)]) == 2
    err = capsys.readouterr().err
    assert str(bad_job) in err and "coat.target_um" in err
    _nothing(dest)


@pytest.mark.parametrize(
    "text",
    ["", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"],
    ids=["empty", "non-finite"],
)
def test_bad_meshes_exit_2(planned, tmp_path, capsys, text) -> None:
    _, out = planned
    mesh = tmp_path / "part.obj"
    mesh.write_text(text)
    dest = tmp_path / "c"
    assert cli.main(["coat", str(out), "--workpiece", str(mesh), "-o", str(dest)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(mesh) in err
    _nothing(dest)


def test_too_large_mesh_exits_2(planned, tmp_path, capsys, monkeypatch) -> None:
    import planner.coat.surface as surface

    _, out = planned
    monkeypatch.setattr(surface, "MAX_VERTICES", 100)
    mesh = tmp_path / "part.obj"
    rows = [f"v {x} {y} 0" for x in range(20) for y in range(20)]
    faces = [
        f"f {1 + 20 * x + y} {21 + 20 * x + y} {22 + 20 * x + y}"
        for x in range(19)
        for y in range(19)
    ]
    mesh.write_text("\n".join(rows + faces) + "\n")
    dest = tmp_path / "c"
    assert cli.main(["coat", str(out), "--workpiece", str(mesh), "-o", str(dest)]) == 2
    err = capsys.readouterr().err
    assert str(mesh) in err and "at most 100 vertices" in err
    _nothing(dest)


def test_no_paint_lands_exits_1(planned, tmp_path, capsys) -> None:
    _, out = planned
    mesh = tmp_path / "far.obj"  # a plate 5 m away from the raster
    mesh.write_text("v 5000 5000 0\nv 5100 5000 0\nv 5000 5100 0\nf 1 2 3\n")
    dest = tmp_path / "c"
    assert cli.main(["coat", str(out), "--workpiece", str(mesh), "-o", str(dest)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no paint lands" in err
    _nothing(dest)


def test_coat_without_workpiece_or_with_a_bad_source_exits_2(planned, tmp_path, capsys) -> None:
    _, out = planned
    dest = tmp_path / "c"
    assert cli.main(["coat", str(out), "-o", str(dest)]) == 2
    assert "--workpiece" in capsys.readouterr().err
    assert cli.main(["coat", str(out), "--from", "plans", "-o", str(dest)]) == 2
    assert "--from" in capsys.readouterr().err
    _nothing(dest)


def test_bad_gun_keys_name_the_file_and_key(planned, tmp_path, capsys) -> None:
    _, out = planned
    job = tmp_path / "job.toml"
    job.write_text(JOB.replace("flow_ml_min = 100.0", "flow_ml_min = -1.0"))
    dest = tmp_path / "c"
    assert cli.main(["coat", str(out), "--job", str(job), "-o", str(dest)]) == 2
    err = capsys.readouterr().err
    assert str(job) in err and "gun.flow_ml_min" in err
    gun = tmp_path / "gun.toml"
    gun.write_text('model = "gaussian"\nsigma_mayor_mm = 20.0\n')
    assert cli.main(["coat", str(out), "--job", str(job), "--gun", str(gun), "-o", str(dest)]) == 2
    err = capsys.readouterr().err
    assert str(gun) in err and "sigma_mayor_mm" in err
    _nothing(dest)


def test_plan_coat_needs_a_job(tmp_path, capsys) -> None:
    from planner.path import patterns
    from planner.path.waypoints import write_waypoints_csv

    csv = tmp_path / "circle.csv"
    write_waypoints_csv(csv, patterns.circle())
    out = tmp_path / "out"
    code = cli.main(["plan", str(csv), "--robot", "suspended7", "-o", str(out), "--coat"])
    assert code == 2
    assert "--coat" in capsys.readouterr().err
    _nothing(out)
