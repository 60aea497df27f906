"""icedem.sweep and icedem.study: the same library calls as `icedem sweep` and `icedem study
NAME`, so the same HDF5 table cell for cell (wall time aside), the keys of their --json, a sweep
stopped by its progress callback resumed by the next call, and the CLI's bad-input messages."""

import json

import numpy as np
import pytest

import icedem
from conftest import EXAMPLES, cli, cli_message, same_as_json

# Two points on the 40 mm sample: 32 particles, a fraction of a second per run.
SWEEP = """
[sweep]
name = "tiny"
scenes = ["compression"]
realizations = 1

[base]
compression = "{base}"

[set]
"compression.diameter_mm" = 40.0

[axes]
"material.mu_b" = {axis}
"""
TIMES = ("wall_s",)  # the wall time of a run or a case is not reproducible
SMALL = ["compression.diameter_mm=40"]


def sweep_file(tmp_path, axis="[0.1, 0.3]", name="sweep.toml"):
    path = tmp_path / name
    path.write_text(SWEEP.format(base=EXAMPLES / "compression.toml", axis=axis))
    return path


def table(path):
    """The sweep table's columns as arrays, by name (the row order is the run order), and its
    text datasets (the sweep file, the resolved base configurations)."""
    h5py = pytest.importorskip("h5py")
    with h5py.File(path, "r") as f:
        columns = {k: v[()] for k, v in f["table"].items()}
        texts = {k: v[()] for k, v in f.items()
                 if isinstance(v, h5py.Dataset) and not k.endswith("row_checksums")}
    assert "sigma_MPa" in columns and "sweep_toml" in texts
    return {**columns, **texts}  # the checksums cover the wall time: not compared


def assert_same_keys(result, expected, skip=()):
    for key, v in expected.items():
        if key in skip:
            continue
        assert key in result, key
        assert same_as_json(result[key], v), (key, result[key], v)


def test_a_sweep_writes_the_table_of_the_cli_and_its_json(tmp_path):
    file = sweep_file(tmp_path)
    code, out, err = cli("sweep", file, "--out", tmp_path / "cli.h5", "--jobs", 2, "--json",
                         "--quiet")
    assert code == 0, err
    expected = json.loads(out)
    s = icedem.sweep(file, out=tmp_path / "py.h5", threads=2)
    assert_same_keys(s, expected, skip=TIMES + ("out",))
    assert s.runs == 2 and s.ran == 2 and s.resumed == 0 and s.complete and s.failures == []
    a, b = table(tmp_path / "cli.h5"), table(tmp_path / "py.h5")
    assert set(a) == set(b)
    for column in a:
        if column != "wall_s":
            np.testing.assert_array_equal(a[column], b[column], err_msg=column)


def test_a_stopped_sweep_is_resumed_by_the_next_call(tmp_path):
    file = sweep_file(tmp_path, axis="[0.1, 0.2, 0.3]")
    out = tmp_path / "resumed.h5"

    def stop_after_the_first_run(p):
        if p["done"] >= 1:
            raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        icedem.sweep(file, out=out, threads=1, progress=stop_after_the_first_run)
    s = icedem.sweep(file, out=out, threads=1)
    assert s.resumed >= 1 and s.resumed + s.ran == s.runs == 3 and s.complete
    again = icedem.sweep(file, out=out)
    assert again.resumed == 3 and again.ran == 0
    # The resumed table is the one a single uninterrupted call writes.
    whole = tmp_path / "whole.h5"
    icedem.sweep(file, out=whole, threads=2)
    a, b = table(out), table(whole)
    for column in a:
        if column != "wall_s":
            np.testing.assert_array_equal(a[column], b[column], err_msg=column)


def test_sweep_errors_are_the_cli_messages(tmp_path):
    file = sweep_file(tmp_path)
    out = tmp_path / "t.h5"
    icedem.sweep(file, out=out)
    other = sweep_file(tmp_path, axis="[0.1, 0.2]", name="other.toml")
    bad = sweep_file(tmp_path, name="bad.toml")
    bad.write_text(bad.read_text().replace('"material.mu_b"', '"material.mu_bb"'))
    for args in ((other, out), (bad, tmp_path / "x.h5")):
        code, _, err = cli("sweep", args[0], "--out", args[1], "--quiet")
        assert code == 2, err
        with pytest.raises(icedem.BadInput) as e:
            icedem.sweep(args[0], out=args[1])
        assert str(e.value) == cli_message(err)
    # restart discards the table of the other sweep.
    assert icedem.sweep(other, out=out, restart=True).ran == 2


def test_a_case_study_has_the_keys_and_numbers_of_the_cli(tmp_path):
    args = ["quasi-static", "--group", "compression speed", "--replicates", 2, "--jobs", 2]
    code, out, err = cli("study", *args, "--set", SMALL[0], "--json")
    assert code == 0, err
    expected = json.loads(out)
    r = icedem.study("quasi-static", group="compression speed", replicates=2, threads=2, set=SMALL)
    assert_same_keys(r, expected, skip=("cases",))
    assert len(r.cases) == len(expected["cases"]) == 4
    for got, want in zip(r.cases, expected["cases"]):
        assert_same_keys(got, want, skip=TIMES + ("cpu_s",))
    reference = [c for c in r.cases if c.reference]
    assert len(reference) == 1 and reference[0].relative_to_reference == 0
    assert all(len(c["values_MPa"]) == 2 for c in r.cases)
    assert r.sections_csv.startswith("group,case,scene,diameter_mm,")


def test_the_particle_size_study_fits_the_size_laws_of_the_cli():
    args = ["--group", "compression", "--case", "D 20 mm", "--case", "D 14 mm", "--replicates", 1]
    code, out, err = cli("study", "particle-size", *args, "--json")
    assert code == 0, err
    expected = json.loads(out)
    r = icedem.study("particle-size", group="compression", cases=["D 20 mm", "D 14 mm"],
                     replicates=1)
    laws = expected["size_laws"]
    assert len(laws) == 3 and same_as_json(r.size_laws, laws)
    # Two sizes: the linear law passes through both points.
    for law in r.size_laws:
        assert law["r2"] == pytest.approx(1) and law["max_relative_residual"] < 1e-12


@pytest.mark.parametrize("name, kwargs, args", [
    ("nope", {}, []),
    ("quasi-static", {"group": "zzz"}, ["--group", "zzz"]),
    ("quasi-static", {"set": ["material.mu_bb=1"]}, ["--set", "material.mu_bb=1"]),
    ("quasi-static", {"set": {"material.mu_b": -1}}, ["--set", "material.mu_b=-1"]),
])
def test_study_errors_are_the_cli_messages(name, kwargs, args):
    code, _, err = cli("study", name, *args)
    assert code == 2, err
    with pytest.raises(icedem.BadInput) as e:
        icedem.study(name, **kwargs)
    assert str(e.value) == cli_message(err)
    assert name in icedem.study_names() or name == "nope"


# The resolution study on two coarse resolutions of small lattice samples (h / D = 2 and 3),
# three pairs each, as tests/test_study_cli.cpp runs it.
RESOLUTION_SETS = ["compression.a1_mm=40", "compression.a2_mm=40", "compression.height_mm=80",
                   "bending.width_mm=40", "bending.height_mm=40", "bending.length_mm=200",
                   "bending.span_mm=160"]


def test_the_resolution_study_is_the_cli_calibration_at_each_size():
    sets = [a for s in RESOLUTION_SETS for a in ("--set", s)]
    code, out, err = cli("study", "resolution", "--spheres-across", "2,3", "--sigma-c", 2.0,
                         "--sigma-f", 1.0, "--max-evaluations", 3, "--quiet", *sets, "--json")
    assert code == 0, err
    expected = json.loads(out)
    lines = []
    r = icedem.study("resolution", spheres_across=[2, 3], sigma_c=2.0, sigma_f=1.0,
                     max_evaluations=3, set=RESOLUTION_SETS, log=lines.append)
    assert_same_keys(r, expected, skip=("fits",))
    assert [f["spheres_across"] for f in r.fits] == [2, 3]
    for got, want in zip(r.fits, expected["fits"]):
        assert_same_keys(got, want, skip=TIMES)
    assert [law["parameter"] for law in r.laws] == ["sigma_n_MPa", "mu_b"]  # alpha is fixed
    # The transfer's predicted gap is the sigma_n^b ratio of the two fits.
    ratio = r.fits[0]["sigma_n_MPa"] / r.fits[1]["sigma_n_MPa"] - 1
    assert r.transfer[0]["predicted_gap"] == pytest.approx(ratio, rel=1e-12)
    assert "calibrating at h/D 2" in lines and r.csv.count("\n") == 3
    # Each size after the first starts at the previous size's fit, unless cold_starts.
    assert [f["start"] for f in r.fits] == ["scaling", "previous_fit"]
    assert "calibrating at h/D 3, starting at the h/D 2 fit and its slopes" in lines, lines
    cold = icedem.study("resolution", spheres_across=[2, 3], sigma_c=2.0, sigma_f=1.0,
                        max_evaluations=1, set=RESOLUTION_SETS, cold_starts=True)
    assert [f["start"] for f in cold.fits] == ["scaling", "scaling"]
    assert cold.fits[0]["sigma_n_MPa"] == cold.fits[1]["sigma_n_MPa"]  # the same Eqs. 12-14 guess


def test_the_resolution_study_without_targets_is_the_cli_error():
    code, _, err = cli("study", "resolution", "--spheres-across", 10)
    assert code == 2
    with pytest.raises(icedem.BadInput) as e:
        icedem.study("resolution", spheres_across=[10])
    assert str(e.value) == cli_message(err)


RANDOM_SWEEP = """
[sweep]
name = "random"
scenes = ["compression"]

[base]
compression = "{base}"

[set]
"compression.lattice" = "random"
"compression.diameter_mm" = 12.0
"compression.a1_mm" = 48.0
"compression.a2_mm" = 48.0
"compression.height_mm" = 72.0
"run.max_steps" = 200

[axes]
"imperfections.seed" = [71, 72]
"""


def test_a_sweeps_random_packings_report_their_trials_with_run_scene_and_seed(tmp_path):
    # The tiny random sample of tests/small_scenes.h on seeds no other test packs (a packing the
    # module already holds reports nothing), 200 steps a run: its packing is the work here.
    path = tmp_path / "random.toml"
    path.write_text(RANDOM_SWEEP.format(base=EXAMPLES / "compression.toml"))
    seen = []
    icedem.sweep(path, out=tmp_path / "random.h5", threads=1, progress=seen.append)
    trials = [p for p in seen if "packing_trial" in p]
    for run, seed in ((0, 71), (1, 72)):
        mine = [t for t in trials if t["run"] == run]
        assert [t["seed"] for t in mine] == [seed, seed] and mine[-1]["last"], mine
        assert mine[0]["line"].startswith(f"sweep: run {run} compression seed {seed}: packing "
                                          "trial 1: draw 0.5000, relaxed in "), mine
        assert mine[0]["scene"] == "compression"
