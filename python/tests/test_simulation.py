"""The engine driven from Python against the CLI: the same digests, checkpoints that `grains`
reads and resumes, settings through the engine's table, averaging to the CLI's bytes."""

import threading

import numpy as np
import pytest

import grains
from conftest import REPO, printed_digest, python


def small_box(n=60, seed=None):
    scene = grains.Scene.builtin("box")
    scene.set("n", n)
    if seed is not None:
        scene.set("seed", seed)
    return scene


def test_a_python_driven_silo_gives_the_digest_grains_run_prints(cli, tmp_path):
    # The documented example, run as a script: its digest is the CLI's, both ways it shows one.
    p = python(REPO / "python" / "examples" / "silo_digest.py", 1000)
    assert p.returncode == 0, p.stderr
    from_python = p.stdout.strip()
    out = tmp_path / "run"
    printed = printed_digest(cli("run", "--scene", "silo", "--steps", 1000, "--out", out))
    assert from_python == printed
    assert cli("digest", out / "state.ckpt").strip() == printed
    assert len(printed) == 64


def test_restore_then_step_is_the_uninterrupted_run():
    sim = grains.Simulation(small_box())
    sim.step(200)
    data = sim.checkpoint()
    twin = grains.Simulation.restore(data)
    assert twin.digest() == sim.digest() and twin.step_number == 200
    assert twin.checkpoint() == data
    sim.step(300)
    twin.step(150)
    twin.step(150)
    assert twin.digest() == sim.digest()
    np.testing.assert_array_equal(twin.positions(), sim.positions())


def test_a_saved_checkpoint_is_a_state_grains_digests_and_resumes(cli, tmp_path):
    sim = grains.Simulation(small_box())
    sim.step(100)
    path = tmp_path / "state.ckpt"
    sim.save(path)
    assert cli("digest", path).strip() == sim.digest()
    resumed = printed_digest(cli("resume", path, "--steps", 250, "--out", tmp_path / "r"))
    sim.step(250)
    assert resumed == sim.digest()
    # And the CLI's checkpoint back into Python continues the same way.
    back = grains.Simulation.load(tmp_path / "r" / "state.ckpt")
    assert back.digest() == sim.digest() and back.step_number == 350


def test_set_changes_the_spec_as_the_cli_set_does(cli, tmp_path):
    scene = grains.Scene.builtin("incline")
    default = scene.to_toml()
    scene.set("n", 150)
    scene.set("theta", 18.5)
    scene.set("length", "12")
    scene.set("dt_guard", False)
    assert (scene.get("n"), scene.get("theta"), scene.get("length")) == ("150", "18.5", "12")
    assert scene.get("dt_guard") == "false"
    assert scene.get("orifice") is None  # a silo key: not a parameter of an incline
    assert scene.to_toml() != default
    assert grains.Scene.from_toml(scene.to_toml()) == scene
    sim = grains.Simulation(scene)
    assert sim.n_mobile == 150 and sim.scene == scene
    sim.step(50)
    printed = printed_digest(cli("run", "--scene", "incline", "--set", "n=150", "--set",
                                 "theta=18.5", "--set", "length=12", "--set", "dt_guard=false",
                                 "--steps", 50, "--out", tmp_path / "run"))
    assert sim.digest() == printed


def test_a_bad_key_or_value_raises_the_engines_message_and_changes_nothing(cli, tmp_path):
    scene = grains.Scene.builtin("box")
    before = scene.to_toml()
    with pytest.raises(grains.InputError) as bad_key:
        scene.set("thetaa", 3)
    message = str(bad_key.value)
    assert "thetaa" in message and "theta" in message and "\n" not in message
    refused = cli("run", "--scene", "box", "--set", "thetaa=3", "--steps", 1, "--out",
                  tmp_path / "x", ok=False)
    assert refused.returncode == 2 and message in refused.stderr
    with pytest.raises(grains.InputError, match=r"restitution.*0 < e <= 1"):
        scene.set("restitution", 1.5)
    with pytest.raises(grains.InputError, match=r"invalid steps = 9007199254740993.*2\^53"):
        grains.Simulation(scene).step(2**53 + 1)
    with pytest.raises(OverflowError):
        grains.Simulation(scene).step(-1)
    with pytest.raises(grains.InputError, match="has no parameter theta"):
        scene.set("theta", 10.0)
    with pytest.raises(grains.InputError, match="invalid n"):
        scene.set("n", 2.5)
    assert scene.to_toml() == before
    with pytest.raises(grains.InputError, match="plane-shear"):
        grains.Scene.builtin("hopper")
    assert isinstance(bad_key.value, grains.GrainsError)


def test_the_arrays_are_the_state_grains_export_writes(cli, tmp_path):
    sim = grains.Simulation(small_box(80))
    sim.step(120)
    sim.save(tmp_path / "s.ckpt")
    cli("export", tmp_path / "s.ckpt", "--out", tmp_path / "s.csv")
    rows = np.genfromtxt(tmp_path / "s.csv", delimiter=",", names=True)
    pos, vel = sim.positions(), sim.velocities()
    assert pos.shape == vel.shape == (len(rows), 2) and pos.dtype == np.float64
    np.testing.assert_array_equal(sim.ids(), rows["id"])
    np.testing.assert_array_equal(pos[:, 1], rows["y"])
    np.testing.assert_array_equal(vel[:, 0], rows["vx"])
    np.testing.assert_array_equal(vel[:, 1], rows["vy"])
    np.testing.assert_array_equal(sim.omega(), rows["omega"])
    np.testing.assert_array_equal(sim.radius(), rows["radius"])
    np.testing.assert_array_equal(sim.fixed(), rows["fixed"] == 1)
    assert int((~sim.fixed()).sum()) == sim.n_mobile == 80
    assert sim.time == sim.step_number * sim.dt


def test_averaging_gives_the_accumulator_and_fields_of_grains_run_and_fields(cli, tmp_path):
    scene = grains.Scene.builtin("incline")
    scene.set("n", 200)
    scene.set("length", 10)
    sim = grains.Simulation(scene)
    sim.start_averaging(average=0.05, settle=0.01, sample_every=0.01, time_blocks=2)
    left = sim.averaging_steps_left
    assert left > 0
    sim.step(left)
    assert sim.averaging_steps_left == 0
    out = tmp_path / "run"
    cli("run", "--scene", "incline", "--set", "n=200", "--set", "length=10", "--settle", 0.01,
        "--average", 0.05, "--sample-every", 0.01, "--time-blocks", 2, "--out", out)
    assert sim.accumulator() == (out / "cg.acc").read_bytes()
    cli("fields", out / "cg.acc", "--out", tmp_path / "f")
    csv = grains.read_fields(tmp_path / "f" / "fields.csv")
    got = sim.fields()
    assert (got.nx, got.ny, got.blocks) == (csv.nx, csv.ny, 2)
    assert set(got.columns) == set(csv.columns) - {"keep"}
    for name in got.columns:
        np.testing.assert_array_equal(got[name], csv[name], err_msg=name)
    assert got.grid("phi").shape == (got.ny, got.nx)
    # The averaging rides in the checkpoint: restored, it is the same averaging.
    twin = grains.Simulation.restore(sim.checkpoint())
    assert twin.accumulator() == sim.accumulator()
    with pytest.raises(grains.InputError, match="already averaging"):
        sim.start_averaging(average=1.0)


def test_averaging_refuses_a_bad_plan_and_fields_need_an_averaging():
    sim = grains.Simulation(small_box())
    with pytest.raises(grains.InputError, match="no averaging"):
        sim.fields()
    with pytest.raises(grains.InputError, match="invalid time_blocks"):
        sim.start_averaging(average=1.0, time_blocks=0)
    with pytest.raises(grains.InputError, match="invalid settle"):
        sim.start_averaging(average=1.0, settle=-1.0)
    assert sim.averaging_steps_left is None


def test_a_corrupt_checkpoint_raises_the_engines_message():
    data = bytearray(grains.Simulation(small_box()).checkpoint())
    data[len(data) // 2] ^= 1
    with pytest.raises(grains.InputError, match="checksum mismatch"):
        grains.Simulation.restore(bytes(data))


def test_stepping_releases_the_gil():
    sim = grains.Simulation(small_box(400))
    worker = threading.Thread(target=sim.step, args=(4000,))
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
    worker.join()
    # With the GIL held the loop could not run until step() returned: a handful of ticks.
    assert ticks > 1000, ticks
    assert sim.step_number == 4000


def test_a_scene_file_numerics_and_keys_are_the_clis(cli, tmp_path):
    toml = cli("scene", "show", "intruder", "--numerics", "fast", "--set", "intruder_radius=2",
               "--set", "n=120")
    path = tmp_path / "intruder.toml"
    path.write_text(toml)
    scene = grains.Scene.builtin("intruder")
    scene.numerics("fast")
    scene.set("intruder_radius", 2)
    scene.set("n", 120)
    assert grains.Scene.load(path) == scene and grains.Scene.from_toml(toml) == scene
    assert scene.get("intruder_height") == "2.5"  # left resting on the flat base: radius + 0.5
    with pytest.raises(grains.InputError, match="paper | fast | soft"):
        scene.numerics("quick")
    keys = dict(grains.Scene.keys())
    listed = cli("scene", "show", "intruder", "--keys")
    assert all(key in listed for key in keys if scene.get(key) is not None)
    assert "theta" in keys and "orifice" in keys and set(grains.Scene.builtins()) >= {"silo"}
    sim = grains.Simulation(scene)
    sim.step(40)
    ran = cli("run", "--scene", path, "--steps", 40, "--out", tmp_path / "run")
    assert printed_digest(ran) == sim.digest()
    with pytest.raises(grains.InputError, match="no-such.toml"):
        grains.Scene.load(tmp_path / "no-such.toml")


def test_a_fault_raises_fault_error_with_the_clis_message(cli, tmp_path):
    # dt twice the collision time, past the guard: grains overlap beyond max_overlap.
    scene = small_box()
    scene.set("dt_guard", False)
    scene.set("dt_over_tc", 2.0)
    sim = grains.Simulation(scene)
    with pytest.raises(grains.FaultError, match="run stopped at step") as fault:
        sim.step(5000)
    refused = cli("run", "--scene", "box", "--set", "n=60", "--set", "dt_guard=false", "--set",
                  "dt_over_tc=2", "--steps", 5000, "--out", tmp_path / "run", ok=False)
    assert refused.returncode != 0 and str(fault.value) in refused.stderr, refused.stderr


def test_docs_python_md_shows_the_example_the_digest_test_runs():
    docs = (REPO / "docs" / "python.md").read_text()
    shown = docs.split("```python\n", 1)[1].split("```", 1)[0]
    example = (REPO / "python" / "examples" / "silo_digest.py").read_text()
    assert example.endswith(shown) and len(shown.splitlines()) == 15
