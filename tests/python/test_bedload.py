"""The bedload Python module: numpy views alias the C++ arrays, a run from Python gives the bits
of the C++ program, a changed slope takes effect, an observer's exception stops a run cleanly,
bad arguments raise naming the parameter. CTest runs it (examples/python/CMakeLists.txt), with
the module on PYTHONPATH and the rheometer program in BEDLOAD_RHEOMETER."""

import gc
import os
import subprocess
import tempfile

import numpy as np
import pytest

import bedload

D = 0.006


def small_config(**fields):
    """The simulation tests' small bed: 6 d x 6 d, three mobile layers under 5 d of water."""
    return bedload.SimulationConfig(length_x=6 * D, length_y=6 * D, layers=3, water_depth=5,
                                    dz=D / 10, **fields)


@pytest.fixture(scope="module")
def deposited():
    """A deposited small bed, shared by the tests that only read it."""
    sim = bedload.Simulation(small_config())
    sim.deposit()
    return sim


def work_dir(name):
    root = os.environ.get("BEDLOAD_TEST_DIR", tempfile.gettempdir())
    path = os.path.join(root, name)
    os.makedirs(root, exist_ok=True)
    return path


def test_grain_views_alias_the_simulation():
    sim = bedload.Simulation(small_config())
    sim.deposit()
    g = sim.grains
    x = g.x
    before = x.copy()
    sim.advance_period()
    # The same memory, now holding the advanced positions.
    assert np.shares_memory(x, sim.grains.x)
    assert np.array_equal(x, sim.grains.x)
    assert not np.array_equal(x, before)
    # Velocities are writeable and the C++ run reads them: with every grain stopped the
    # transport rate (a sum over the grains' v_x in C++) is zero.
    assert sim.transport_rate != 0.0
    g.vx[:] = 0.0
    assert sim.transport_rate == 0.0
    # Positions, forces, radii and ids are read-only.
    for name in ("x", "z", "fx", "radius", "id", "fixed"):
        with pytest.raises(ValueError):
            getattr(sim.grains, name)[0] = 1
    # The views keep the run alive, and stay valid across the spatial sorts of later periods.
    ids = g.id.copy()
    for _ in range(60):
        sim.advance_period()
    assert np.shares_memory(g.id, sim.grains.id)
    assert sorted(g.id) == sorted(ids)
    del sim
    gc.collect()
    assert np.isfinite(g.x).all() and len(g.x) == len(ids)


def test_profiles_and_their_time_average(deposited):
    sim = bedload.Simulation(small_config())
    sim.deposit()
    p = sim.profile()
    n = len(p["z"])
    assert p["stress"].shape == (n, 3, 3) and p["velocity"].shape == (n, 3)
    assert p["phi"].max() > 0.4
    average = bedload.ProfileAverage(sim, start=sim.time, window=0.05, batches=5)
    for _ in range(5):
        sim.advance_period(samples=1)
        assert average.add_samples(sim) == 1
    r = average.result(sim)
    assert r["samples"] == 5 and r["batches"] == 5
    assert r["mean"]["phi"].shape == (n,)
    assert (r["standard_error"]["phi"] >= 0).all()
    # Pressure is -sigma_zz, and the bed is in compression.
    assert np.allclose(r["mean"]["pressure"], -r["mean"]["stress"][:, 2, 2])
    assert r["mean"]["pressure"].max() > 0
    column = sim.fluid_column()
    assert column["u"].shape == column["z"].shape


def test_the_fits_recover_the_laws_they_fit():
    i = np.geomspace(1e-3, 1.0, 40)
    mu = 0.32 + (0.8 - 0.32) / (0.3 / i + 1)
    fit = bedload.fit_mu_of_i(i, mu)
    assert fit["value"]["mu1"] == pytest.approx(0.32, rel=1e-8)
    assert fit["value"]["mu2"] == pytest.approx(0.8, rel=1e-8)
    assert fit["value"]["I0"] == pytest.approx(0.3, rel=1e-8)
    phi = 0.58 / (1 + 0.3 * i)
    fit = bedload.fit_phi_of_i(i, phi, np.full_like(i, 0.01))
    assert fit["value"]["phi_max"] == pytest.approx(0.58, rel=1e-8)
    assert fit["weighted"]


def test_a_python_run_gives_the_bits_of_the_program():
    flags = ["--spinup", "0.3", "--duration", "0.4", "--batches", "2", "--max-steady-wait", "0",
             "--seed", "3"]
    program = work_dir("program_run")
    module = work_dir("module_run")
    subprocess.run([os.environ["BEDLOAD_RHEOMETER"], "--preset", "quick", "--out", program,
                    "--overwrite"] + flags, check=True, capture_output=True)
    summary = bedload.rheometer.run(preset="quick", out=module, overwrite=True, spinup=0.3,
                                    duration=0.4, batches=2, max_steady_wait=0, seed=3)
    for name in ("profiles.csv", "timeseries.csv", "fit.csv"):
        with open(os.path.join(program, name), "rb") as a, open(os.path.join(module, name),
                                                                "rb") as b:
            assert a.read() == b.read(), name
    assert summary["seed"] == 3 and summary["complete"]


def test_a_checkpoint_continues_with_the_same_bits(deposited):
    a = bedload.Simulation(small_config())
    a.deposit()
    a.run(0.05)
    path = work_dir("checkpoint.bin")
    a.save_checkpoint(path)
    b = bedload.Simulation.load(path)
    assert b.time == a.time and b.model == "paper"
    a.run(0.05)
    b.run(0.05)
    assert np.array_equal(a.grains.x, b.grains.x)
    assert np.array_equal(a.grains.vx, b.grains.vx)
    assert a.transport_rate == b.transport_rate


def test_a_changed_slope_and_depth_take_effect():
    a = bedload.Simulation(small_config())
    b = bedload.Simulation(small_config())
    a.deposit()
    b.deposit()
    a.run(0.2)
    b.run(0.2)
    b.set_flow(0.15, water_depth=7)
    assert b.config.slope == 0.15 and b.config.water_depth == 7
    # The column reaches 2 d higher, to within a cell.
    rise = b.fluid_column()["z"].max() - a.fluid_column()["z"].max()
    assert rise == pytest.approx(2 * D, abs=D / 10)
    a.run(0.3)
    b.run(0.3)
    # Steeper: the weight that drives the flow rises with tan(alpha), by 50% once steady; the
    # column, which needs about a second to develop, has gone part of the way in 0.3 s (+33%
    # measured), and the grains move faster.
    assert b.shields_number > 1.2 * a.shields_number
    assert b.transport_rate > a.transport_rate


def test_an_observer_exception_stops_the_run_cleanly():
    sim = bedload.Simulation(small_config())
    sim.deposit()
    seen = []

    def observer(s):
        seen.append(s.time)
        if len(seen) == 3:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        sim.run(1.0, observer=observer)
    # Stopped at the end of the third period, whole: it goes on by one more period.
    assert len(seen) == 3 and sim.time == seen[-1]
    period = seen[2] - seen[1]
    assert period == pytest.approx(sim.config.coupling_period, abs=sim.time_step)
    sim.advance_period()
    assert sim.time == pytest.approx(seen[-1] + period, rel=1e-12)


def test_bad_arguments_raise_naming_the_parameter():
    with pytest.raises(TypeError, match="no parameter 'diamter'"):
        bedload.SimulationConfig(diamter=0.006)
    with pytest.raises(ValueError, match="diameter"):
        bedload.Simulation(small_config(diameter=-0.006))
    c = small_config()
    with pytest.raises(ValueError, match="drag.*one of dallavalle, di-felice"):
        c.drag = "newton"
    with pytest.raises(ValueError, match="restitution"):
        small_config(restitution=1.5).validate()
    with pytest.raises(ValueError, match="--water-depth"):
        bedload.rheometer.run(out=work_dir("bad_depth"), water_depth=-3)
    with pytest.raises(ValueError, match="--no-such-flag"):
        bedload.rheometer.run(out=work_dir("bad_flag"), no_such_flag=1)
    with pytest.raises(ValueError, match="friction"):
        bedload.fit_mu_of_i([1e-2, 1e-1], [0.3])


def test_policies_and_contact_laws_are_chosen_by_name():
    c = small_config()
    c.drag = "di-felice"
    c.kernel = "gaussian"
    assert bedload.Simulation(c).model == "selectable"
    c = small_config()
    c.contact = "hertz"
    assert bedload.Simulation(c).model == "hertz"
    c = small_config()
    c.lubrication = "stokes"
    assert bedload.Simulation(c).model == "stokes"
    c.drag = "stokes"
    with pytest.raises(ValueError, match="drag_choice"):
        bedload.Simulation(c)


def test_a_sweep_runs_and_collects_its_table():
    import json
    import shutil

    source = os.path.join(os.path.dirname(__file__), "..", "sweep", "plan.json")
    root = work_dir("sweep")
    shutil.rmtree(root, ignore_errors=True)
    os.makedirs(root)
    manifest = os.path.join(root, "plan.json")
    shutil.copy(source, manifest)
    rows = bedload.sweep.run(manifest, jobs=2, threads_per_case=1,
                             rheometer=os.environ["BEDLOAD_RHEOMETER"])
    assert [r["name"] for r in rows] == ["shields-0.3", "shields-0.45", "steeper"]
    assert all(r["status"] == "finished" for r in rows)
    with open(os.path.join(root, "out", "shields-0.3", "summary.json")) as f:
        # The table writes ten significant digits.
        assert float(rows[0]["transport_rate"]) == pytest.approx(json.load(f)["transport_rate"],
                                                                 rel=1e-9)
    with pytest.raises(ValueError, match="no_such"):
        bad = os.path.join(root, "bad.json")
        with open(bad, "w") as f:
            json.dump({"out": "o", "no_such": 1}, f)
        bedload.sweep.run(bad)
    with pytest.raises(FileNotFoundError, match="BEDLOAD_SWEEP"):
        bedload.sweep.run(manifest, program=os.path.join(root, "no_such_program"))


def test_size_classes_are_set_from_python():
    c = small_config()
    c.grain_classes = [{"diameter": D, "layers": 2}, {"diameter": D / 2, "layers": 1,
                                                       "placement": "top"}]
    assert c.grain_classes[1] == {"diameter": D / 2, "layers": 1.0, "share": 0.0,
                                  "placement": "top"}
    sim = bedload.Simulation(c)
    radii = np.unique(np.round(sim.grains.radius[sim.grains.fixed == 0] / D, 6))
    assert list(radii) == [0.25, 0.5]
    with pytest.raises(TypeError, match="no field 'size'"):
        c.grain_classes = [{"size": D}]
    with pytest.raises(ValueError, match="placement"):
        c.grain_classes = [{"diameter": D, "layers": 1, "placement": "bottom"}]


def test_the_rheology_of_the_averages_follows_its_definitions():
    sim = bedload.Simulation(small_config())
    sim.deposit()
    sim.run(0.3)
    average = bedload.ProfileAverage(sim, start=sim.time, window=0.3, batches=3)
    sim.run(0.3, observer=lambda s: average.add_samples(s), samples=1)
    result = average.result(sim)
    r = average.rheology(sim)
    mean = result["mean"]
    p = mean["pressure"]
    loaded = p > 0
    assert loaded.any()
    # mu = tau_xz / P and I = |dv/dz| d / sqrt(P / rho_p) wherever P > 0, to rounding.
    assert np.allclose(r["friction"][loaded], mean["shear_stress"][loaded] / p[loaded],
                       rtol=1e-12, atol=0)
    c = sim.config
    assert np.allclose(r["inertial_number"][loaded],
                       np.abs(r["shear_rate"][loaded]) * c.diameter /
                       np.sqrt(p[loaded] / c.particle_density), rtol=1e-12, atol=0)
    # The weight term of Eq. 12 falls to 0 at the free surface and grows downwards.
    assert r["weight"][-1] == pytest.approx(0.0, abs=1e-9 * r["weight"].max())
    assert np.all(np.diff(r["weight"]) <= 1e-12 * r["weight"].max())
    assert set(np.unique(r["part"])) <= {0.0, 1.0, 2.0}
    assert r["shields"] > 0 and r["bed_shear_stress"] > 0
    assert result["fluid"]["u"].max() > 0
    dense = r["dense"]
    assert (dense["inertial_number"] >= 1e-3).all()
    assert r["mu_fit"] is None or r["mu_fit"]["points"] == len(dense["inertial_number"])
