"""icedem.calibrate and icedem.invert with a Python forward function of known answer (the
scaling law's form: strengths proportional to sigma_n^b, their ratio a function of mu_b), the
DEM calibration against `icedem calibrate --json`, and the CLI's bad-input messages."""

import json
import threading
import time

import pytest

import icedem
from conftest import EXAMPLES, SMALL_BOTH, assert_same_as_cli, cli, cli_message, same_as_json


def law(p):
    """sigma_c = 3 sigma_n (1 + mu_b), sigma_f = 1.5 sigma_n: the ratio 2 (1 + mu_b) fixes mu_b,
    then either strength fixes sigma_n."""
    return 3.0 * p["sigma_n_MPa"] * (1.0 + p["mu_b"]), 1.5 * p["sigma_n_MPa"]


EXAMPLES_CONFINED = EXAMPLES / "confined.toml"

# Targets of the known answer sigma_n = 1.2 MPa, mu_b = 0.35 (alpha fixed at 1).
SIGMA_N, MU_B = 1.2, 0.35
TARGETS = dict(sigma_c=3.0 * SIGMA_N * (1 + MU_B), sigma_f=1.5 * SIGMA_N)


@pytest.mark.parametrize("method", ["scaling", "bobyqa"])
def test_a_python_forward_converges_on_the_known_answer(method):
    r = icedem.calibrate(**TARGETS, forward=law, method=method, max_evaluations=40,
                         tolerance=1e-3, sensitivity=False)
    assert r.feasible and r.status == "converged"
    assert r.parameters["sigma_n_MPa"] == pytest.approx(SIGMA_N, rel=2e-3)
    assert r.parameters["mu_b"] == pytest.approx(MU_B, abs=3e-3)
    assert r.parameters["alpha"] == 1.0
    assert r.run_overrides == []
    assert len(r.history.sigma_n_MPa) == r.evaluations


def test_a_batch_forward_and_threads_find_the_same_point():
    calls = []

    def batch(points):
        calls.append(len(points))
        return [law(p) for p in points]

    one = icedem.calibrate(**TARGETS, forward=law, threads=1, max_evaluations=40)
    lock = threading.Lock()
    in_flight = [0, 0]  # now, most at once

    def threaded(p):
        with lock:
            in_flight[0] += 1
            in_flight[1] = max(in_flight)
        time.sleep(0.2)  # without the GIL: the batch's other threads start meanwhile
        with lock:
            in_flight[0] -= 1
        return law(p)

    many = icedem.calibrate(**TARGETS, forward=threaded, threads=4, max_evaluations=40)
    batched = icedem.calibrate(**TARGETS, forward=batch, batch=True, threads=4,
                               max_evaluations=40)
    assert one.parameters == many.parameters == batched.parameters
    assert one.evaluations == many.evaluations == batched.evaluations
    assert sum(calls) >= batched.evaluations and max(calls) > 1
    assert in_flight[1] > 1  # the stencils' points ran side by side


def test_the_journal_resumes_a_python_calibration(tmp_path):
    out = tmp_path / "cal.h5"
    first = icedem.calibrate(**TARGETS, forward=law, out=out)
    again = icedem.calibrate(**TARGETS, forward=law, out=out)
    assert again.reused_evaluations == first.evaluations
    assert again.parameters == first.parameters


def test_a_posterior_needs_the_dem_forward():
    with pytest.raises(icedem.BadInput, match="posterior needs icedem's DEM forward"):
        icedem.calibrate(**TARGETS, forward=law, posterior=True)


def test_an_exception_in_the_forward_function_is_raised():
    def broken(p):
        raise ZeroDivisionError("model failed")

    with pytest.raises(ZeroDivisionError, match="model failed"):
        icedem.calibrate(**TARGETS, forward=broken)


def test_rejected_points_and_unreached_targets():
    # A forward that can only reach ratios 2..4 cannot reach ratio 5 (mu_b <= 1).
    with pytest.raises(icedem.NotReached) as e:
        icedem.calibrate(sigma_c=7.5, sigma_f=1.5, forward=law, max_evaluations=10)
    assert e.value.exit_code == 4 and not e.value.result.feasible
    r = icedem.calibrate(sigma_c=7.5, sigma_f=1.5, forward=law, max_evaluations=10, check=False)
    assert r.status in ("unreachable", "max_evaluations", "not_converged")
    never = icedem.calibrate(**TARGETS, forward=lambda p: None, max_evaluations=3, check=False)
    assert never.status == "failed"


def test_the_dem_calibration_equals_the_cli_json():
    args = ["--target", "bohai-mean", "--max-evaluations", "1", "--no-sensitivity"]
    for s in SMALL_BOTH:
        args += ["--set", s]
    code, out, err = cli("calibrate", *args, "--json", "--quiet", "--out", "")
    assert code == 4, err
    with pytest.raises(icedem.NotReached) as e:
        icedem.calibrate(target="bohai-mean", max_evaluations=1, sensitivity=False, set=SMALL_BOTH)
    assert str(e.value) == cli_message(err)
    assert_same_as_cli(e.value.result, out,
                       skip=("wall_s", "total_wall_s", "wall_to_tolerance_s"))


def test_the_log_hears_each_random_packing_with_its_scene_and_seed():
    # The tiny random sample of tests/small_scenes.h on seeds 31 and 32, which no other test packs
    # (a packing the module already holds reports nothing).
    tiny = ['compression.lattice="random"', "compression.diameter_mm=12", "compression.a1_mm=48",
            "compression.a2_mm=48", "compression.height_mm=72", "bending.diameter_mm=24",
            "bending.length_mm=300", "bending.span_mm=240", "bending.loading_speed_m_s=0.0125",
            "imperfections.position_jitter=0.0005", "imperfections.seed=31"]
    lines = []
    with pytest.raises(icedem.NotReached):
        icedem.calibrate(sigma_c=3, sigma_f=1, set=tiny, realizations=2, max_evaluations=1,
                         sensitivity=False, log=lines.append)
    for seed in (31, 32):
        mine = [l for l in lines if l.startswith(f"compression seed {seed}: packing trial ")]
        assert mine[0].startswith(f"compression seed {seed}: packing trial 1: draw 0.5000, "), mine
        assert "; packed at draw 0." in mine[-1], mine
    assert not [l for l in lines if "bending seed" in l and "packing" in l]


def test_a_python_calibration_writes_the_journal_the_cli_resumes(tmp_path):
    # One problem, one journal: the CLI on the same problem finds every point Python ran and
    # prints the result Python returned, the posterior included.
    out = tmp_path / "cal.h5"
    posterior = {"posterior.design_points": 6, "posterior.iterations": 1}
    r = icedem.calibrate(sigma_c=3.1, sigma_f=1.25, max_evaluations=3, sensitivity=False,
                         set=SMALL_BOTH, out=out, posterior=True, settings=posterior,
                         threads=1, check=False)
    assert r.posterior["samples"] > 0
    args = ["--sigma-c", "3.1", "--sigma-f", "1.25", "--max-evaluations", "3",
            "--no-sensitivity", "--posterior", "--threads", "1"]
    for s in SMALL_BOTH:
        args += ["--set", s]
    calibration = tmp_path / "posterior.toml"
    calibration.write_text("[posterior]\ndesign_points = 6\niterations = 1\n")
    code, stdout, err = cli("calibrate", calibration, *args, "--json", "--quiet", "--out", out)
    assert code in (0, 4), err
    # A resumed calibration counts the journal's points as reused, not as evaluations made.
    counts = ("evaluations", "reused_evaluations", "start_evaluations", "search_evaluations",
              "evaluations_to_tolerance")
    expected = assert_same_as_cli(r, stdout, skip=("wall_s", "total_wall_s",
                                                   "wall_to_tolerance_s", "out", "posterior",
                                                   *counts))
    assert expected["reused_evaluations"] == r.evaluations and expected["evaluations"] == 0
    for key in ("free", "mean", "sd", "ci95", "samples", "forward_evaluations"):
        assert same_as_json(r.posterior[key], expected["posterior"][key]), key
    assert expected["posterior"]["forward_runs"] == 0  # every posterior run came from Python's


def test_bad_calibration_input_raises_with_the_cli_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[targets]\ndataset = "bohai-mean"\n[method]\nmax_evals = 3\n')
    code, _, err = cli("calibrate", bad, "--quiet", "--out", "")
    assert code == 2
    with pytest.raises(icedem.BadInput) as e:
        icedem.calibrate(bad)
    assert str(e.value) == cli_message(err)
    code, _, err = cli("calibrate", "--quiet", "--out", "")
    with pytest.raises(icedem.BadInput) as e:
        icedem.calibrate()
    assert code == 2 and str(e.value) == cli_message(err)
    with pytest.raises(icedem.BadInput, match="method.name"):
        icedem.calibrate(target="bohai-mean", method="newton", forward=law)


def test_a_table_that_is_no_table_raises_with_the_cli_message(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_text("not hdf5")
    code, _, err = cli("calibrate", "--sigma-c", "3", "--sigma-f", "1.2", "--table", junk,
                       "--quiet", "--out", "")
    assert code == 2
    with pytest.raises(icedem.BadInput) as e:
        icedem.calibrate(sigma_c=3, sigma_f=1.2, table=junk)
    assert str(e.value) == cli_message(err) and "junk.h5" in str(e.value)


def test_invert_with_a_python_forward_recovers_each_pair():
    truth = [(1.0, 0.2), (1.6, 0.5), (0.8, 0.8)]
    pairs = [(*law({"sigma_n_MPa": sn, "mu_b": mu}), f"p{i}") for i, (sn, mu) in enumerate(truth)]
    r = icedem.invert(pairs, forward=law, tolerance=1e-3, threads=2)
    assert r.pairs == 3 and r.feasible == 3 and r.within_tolerance == 3
    for row, (sn, mu) in zip(r.rows, truth):
        assert row["sigma_n_MPa"] == pytest.approx(sn, rel=2e-3)
        assert row["mu_b"] == pytest.approx(mu, abs=5e-3)
    assert r.csv.splitlines()[0].startswith("id,")


def test_invert_takes_arrays_and_data_frames():
    import numpy as np

    class Frame:  # what invert asks of a pandas DataFrame
        def __init__(self, rows):
            self.rows = rows

        def to_dict(self, orient):
            assert orient == "records"
            return self.rows

    pairs = [law({"sigma_n_MPa": 1.0, "mu_b": 0.2}), law({"sigma_n_MPa": 1.6, "mu_b": 0.5})]
    by_tuple = icedem.invert(pairs, forward=law)
    by_array = icedem.invert(np.array(pairs), forward=law)
    by_frame = icedem.invert(Frame([{"id": "a", "sigma_c_MPa": c, "sigma_f_MPa": f}
                                    for c, f in pairs]), forward=law)
    assert [r["mu_b"] for r in by_array.rows] == [r["mu_b"] for r in by_tuple.rows]
    assert [r["mu_b"] for r in by_frame.rows] == [r["mu_b"] for r in by_tuple.rows]
    assert by_frame.rows[0]["id"] == "a"


def test_invert_bad_input():
    with pytest.raises(icedem.BadInput, match="two unknowns"):
        icedem.invert([(1, 1)], constraint="none", forward=law)
    with pytest.raises(icedem.BadInput, match="must be > 0"):
        icedem.invert([(1, -1)], forward=law)


def test_invert_calibrates_a_confined_row_with_three_targets_as_the_cli_does(tmp_path):
    # A row with a confined strength is a three-target calibration of its own (cal::invert_rows,
    # as `icedem invert`), a plain row goes the table: every row the CLI's JSON to the last
    # digit, from the CSV and from dicts alike. The small lattice and a budget of 8 evaluations
    # keep it a few seconds (the row need not reach its targets to be the same).
    budget = tmp_path / "budget.toml"
    budget.write_text("[method]\nmax_evaluations = 8\nsensitivity = false\n")
    table = tmp_path / "pairs.csv"
    table.write_text("id,sigma_c_MPa,sigma_f_MPa,sigma_confined_MPa\n"
                     "three,1.8,0.8,3.5\ntwo,1.6,0.7,\n")
    flags = ["--constraint", "alpha=1", "--range", "0,0.6", "--table-points", "4",
             "--calibration", budget]
    for s in SMALL_BOTH:
        flags += ["--set", s]
    code, out, err = cli("invert", table, *flags, "--json", "--quiet")
    assert code == 0, err
    expected = json.loads(out)
    options = dict(calibration=str(budget), constraint="alpha=1", range=(0, 0.6), table_points=4,
                   set=SMALL_BOTH)
    rows = [{"id": "three", "sigma_c_MPa": 1.8, "sigma_f_MPa": 0.8, "sigma_confined_MPa": 3.5},
            {"id": "two", "sigma_c_MPa": 1.6, "sigma_f_MPa": 0.7, "sigma_confined_MPa": None}]
    for pairs in (str(table), rows):
        r = icedem.invert(pairs, **options)
        assert r.rows[0]["three_targets"] and "three_targets" not in r.rows[1]
        assert r.evaluations == expected["evaluations"]
        for got, want in zip(r.rows, expected["rows"]):
            for key, v in want.items():
                assert same_as_json(got[key], v), (key, got[key], v)
    # A forward of your own has no confined prism: refused, naming the column.
    with pytest.raises(icedem.BadInput, match="sigma_confined_MPa"):
        icedem.invert(str(table), forward=law)
    # The prism's file with no row to run it for, as --confined: refused.
    with pytest.raises(icedem.BadInput, match="no row has a sigma_confined_MPa"):
        icedem.invert([(1.6, 0.7)], confined=EXAMPLES_CONFINED)
    # Constraint none: only when every row gives its confined strength, as the CLI says.
    with pytest.raises(icedem.BadInput, match="fixes two unknowns"):
        icedem.invert(str(table), constraint="none", **{k: v for k, v in options.items()
                                                        if k != "constraint"})


def test_ctrl_c_stops_a_calibration_with_a_python_forward():
    import _thread

    def slow(p):
        time.sleep(0.1)
        return law(p)

    timer = threading.Timer(0.3, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        icedem.calibrate(**TARGETS, forward=slow, method="bobyqa", max_evaluations=200,
                         tolerance=1e-9)
    timer.join()


def test_the_resolved_calibration_file_is_the_cli_print_config():
    from conftest import EXAMPLES

    code, out, err = cli("calibrate", EXAMPLES / "calibrate.toml", "--print-config")
    assert code == 0, err
    assert icedem.calibration_toml(EXAMPLES / "calibrate.toml") == out
    fast = icedem.calibration_toml(EXAMPLES / "calibrate.toml",
                                   settings={"method.max_evaluations": 5})
    assert "max_evaluations = 5" in fast
