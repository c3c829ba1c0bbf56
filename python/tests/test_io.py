"""The readers on files the CLI writes: checkpoints against `grains export` and the engine's
clock, accumulators against the run's manifest, dumps of every format against the checkpoint,
fields.csv; refusals of corrupt files in one line."""

import json

import numpy as np
import pytest

import grains
from conftest import python

INCLINE = ("--scene", "incline", "--set", "n=200", "--set", "length=10")
AVERAGING = ("--settle", 0.01, "--average", 0.05, "--sample-every", 0.01)


def export(cli, ckpt, tmp_path):
    cli("export", ckpt, "--out", tmp_path / "export.csv")
    return np.genfromtxt(tmp_path / "export.csv", delimiter=",", names=True)


def test_a_checkpoint_reads_to_the_numbers_grains_export_writes_and_its_clock(cli, tmp_path):
    run = tmp_path / "run"
    cli("run", *INCLINE, *AVERAGING, "--time-blocks", 2, "--out", run)  # to the end of averaging
    ck = grains.read_checkpoint(run / "state.ckpt")
    rows = export(cli, run / "state.ckpt", tmp_path)
    p = ck.particles
    assert len(p) == len(rows) and ck.n_mobile == 200
    for c in ("x", "y", "vx", "vy", "omega", "radius", "id", "fixed"):
        np.testing.assert_array_equal(getattr(p, c), rows[c], err_msg=c)
    manifest = json.loads((run / "manifest.json").read_text())
    sim = grains.Simulation.load(run / "state.ckpt")
    assert ck.step == manifest["steps"] == sim.step_number
    assert (ck.time, ck.dt) == (sim.time, sim.dt) and ck.time == ck.step * ck.dt
    assert grains.Scene.from_toml(ck.spec_toml) == sim.scene
    assert ck.ref_pos.shape == (len(p), 2) and ck.wall is None and "cg" in ck.attachments
    assert ck.engine_version and ck.format_version in (2, 3)
    acc = grains.read_accumulator(run / "cg.acc")
    g = acc.header.grid
    assert len(acc.blocks) == manifest["cg"]["blocks"] == 2
    assert acc.header.kind == "time_block" and acc.header.time_blocks == 2
    assert all(len(b.sums[name]) == g.cells for b in acc.blocks for name in grains.SUMS)
    # A snapshot every 0.01 over 0.05: 5 samples, split between the two time blocks.
    assert sum(b.samples for b in acc.blocks) == 5 and all(b.samples > 0 for b in acc.blocks)
    assert all(np.all(b.sums["Mass"] >= 0) and b.sums["Mass"].sum() > 0 for b in acc.blocks)


def test_a_plane_shear_checkpoint_reads_with_its_wall(cli, tmp_path):
    run = tmp_path / "run"
    cli("run", "--scene", "plane-shear", "--numerics", "fast", "--set", "n=120", "--set",
        "length=10", "--steps", 300, "--out", run)
    ck = grains.read_checkpoint(run / "state.ckpt")
    assert ck.format_version == 3
    rows = export(cli, run / "state.ckpt", tmp_path)
    for c in ("x", "y", "vx", "vy"):
        np.testing.assert_array_equal(getattr(ck.particles, c), rows[c], err_msg=c)
    assert ck.wall is not None and ck.wall.x > 0.0, ck.wall


@pytest.mark.parametrize("fmt", ["vtp", "vtp-zlib", "vtp-ascii", "xyz", "lammps"])
def test_dumps_read_to_the_state_of_their_step(cli, tmp_path, fmt):
    run = tmp_path / "run"
    scene = grains.Scene.builtin("box")
    dt = grains.Simulation(scene).dt
    fmt, _, encoding = fmt.partition("-")
    extra = ("--vtp-encoding", encoding) if encoding else ()
    # One dump every 100 steps, 300 steps: the last dump is the final state.
    cli("run", "--scene", "box", "--steps", 300, "--dump", 100 * dt, "--dump-format", fmt,
        *extra, "--out", run)
    dumps = grains.read_dumps(run / "dump")
    assert [d.step for d in dumps] == [0, 100, 200, 300][-len(dumps):] and len(dumps) >= 3
    last = dumps[-1]
    ck = grains.read_checkpoint(run / "state.ckpt")
    assert (last.step, last.time) == (ck.step, ck.time)
    p = ck.particles
    for c in ("id", "radius", "y", "vx", "vy", "omega", "fixed"):
        np.testing.assert_array_equal(getattr(last, c), getattr(p, c), err_msg=c)
    length = float(grains.Scene.from_toml(ck.spec_toml).get("length"))
    wrapped = p.x - np.floor(p.x / length) * length  # Domain::wrap_x
    wrapped[wrapped >= length] = 0.0
    np.testing.assert_array_equal(last.x, wrapped)
    np.testing.assert_allclose(last.speed, np.hypot(p.vx, p.vy), rtol=1e-15)


def test_fields_csv_reads_as_cell_major_columns(cli, tmp_path):
    run = tmp_path / "run"
    cli("run", *INCLINE, "--steps", 300, *AVERAGING, "--out", run)
    cli("fields", run / "cg.acc", "--out", tmp_path / "f")
    f = grains.read_fields(tmp_path / "f" / "fields.csv")
    acc = grains.read_accumulator(run / "cg.acc")
    assert (f.nx, f.ny) == (acc.header.grid.nx, acc.header.grid.ny)
    assert all(name in f and name + "_err" in f for name in grains.FIELD_NAMES)
    assert np.all(np.diff(f.grid("y")[:, 0]) > 0)  # rows of cells bottom to top
    assert np.all(f["samples"] == sum(b.samples for b in acc.blocks))


def test_a_flipped_bit_and_a_truncated_fields_file_are_refused_in_one_line(cli, tmp_path):
    run = tmp_path / "run"
    cli("run", "--scene", "box", "--set", "n=60", "--steps", 50, "--settle", 0, "--average",
        0.05, "--sample-every", 0.01, "--out", run)
    data = bytearray((run / "state.ckpt").read_bytes())
    data[len(data) - 40] ^= 1  # inside the last attachment, just before the 32-byte seal
    flipped = tmp_path / "flipped.ckpt"
    flipped.write_bytes(bytes(data))
    with pytest.raises(grains.InputError, match="checksum mismatch"):
        grains.read_checkpoint(flipped)
    acc = bytearray((run / "cg.acc").read_bytes())
    acc[30] ^= 1
    (tmp_path / "flipped.acc").write_bytes(bytes(acc))
    with pytest.raises(grains.InputError):
        grains.read_accumulator(tmp_path / "flipped.acc")
    cli("fields", run / "cg.acc", "--out", tmp_path / "f")
    text = (tmp_path / "f" / "fields.csv").read_text()
    last_row = text.rstrip("\n").rsplit("\n", 1)[1]
    cut = tmp_path / "cut.csv"
    cut.write_text(text[:len(text) - len(last_row) // 2])  # the last row cut in half
    for bad, words in ((flipped, "checksum mismatch"), (cut, "truncated")):
        p = python("-m", "grains", bad)
        assert p.returncode == 2, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1 and words in p.stderr, p.stderr
    p = python("-m", "grains", run / "state.ckpt")
    assert p.returncode == 0 and p.stdout.startswith("checkpoint format"), p.stderr
