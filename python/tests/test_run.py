"""icedem.run: the same run as `icedem run --json` to the last digit, configurations from a path,
TOML text or a dict, overrides as --set, the CLI's bad-input messages, divergence, threads,
Ctrl-C and the result file."""

import _thread
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import icedem
from conftest import EXAMPLES, SMALL, assert_same_as_cli, cli, cli_message

COMPRESSION = EXAMPLES / "compression.toml"
BENDING = EXAMPLES / "bending.toml"
SMALL_BEAM = {"bending.diameter_mm": 24, "bending.length_mm": 300, "bending.span_mm": 240,
              "bending.loading_speed_m_s": 0.0125}


def sets(overrides):
    text = {True: "true", False: "false"}
    return [a for k, v in overrides.items()
            for a in ("--set", f"{k}={text[v] if isinstance(v, bool) else v}")]


def test_compression_example_equals_the_cli_json():
    code, out, err = cli("run", COMPRESSION, "--json", "--quiet")
    assert code == 0, err
    r = icedem.run(str(COMPRESSION))
    expected = assert_same_as_cli(r, out)
    assert repr(r.peak_stress_MPa) == out.split('"peak_stress_MPa": ')[1].split(",")[0]
    assert r.status == "ok" and expected["scene"] == "compression"


def test_bending_with_overrides_equals_the_cli_json():
    code, out, err = cli("run", BENDING, *sets(SMALL_BEAM), "--section", "nominal", "--json",
                         "--quiet")
    assert code == 0, err
    r = icedem.run(BENDING, SMALL_BEAM, section="nominal")
    assert_same_as_cli(r, out)
    assert r.section == "nominal" and r.span_mm is not None and r.breaks_near_platens is None


def test_text_dict_and_set_strings_give_the_run_of_the_file():
    by_file = icedem.run(COMPRESSION, SMALL)
    text = COMPRESSION.read_text()
    by_text = icedem.run(text, ["compression.diameter_mm=40"])
    config = {"scene": "compression", "compression": {"diameter_mm": 40}}
    # A dict of sections with only some keys: the rest take their defaults, as in a file.
    reference = icedem.run(icedem.resolved_config(COMPRESSION, SMALL))
    by_dict = icedem.run(icedem.resolved_config(config))
    assert by_text.peak_stress_MPa == by_file.peak_stress_MPa == reference.peak_stress_MPa
    assert by_text.steps == by_file.steps
    assert by_dict.scene == "compression" and by_dict.particles > 0


def test_curve_and_breaks_are_arrays_and_the_result_file_holds_them(tmp_path):
    h5py = pytest.importorskip("h5py")
    r = icedem.run(COMPRESSION, SMALL)
    n = len(r.curve.time_s)
    assert n > 10
    for k in ("displacement_m", "force_N", "stress_Pa", "strain"):
        assert isinstance(r.curve[k], np.ndarray) and r.curve[k].shape == (n,)
    assert r.curve.stress_Pa.max() <= r.peak_stress_MPa * 1e6
    assert len(r.breaks.step) == r.broken_tension + r.broken_shear
    assert r.breaks.position_m.shape == (len(r.breaks.step), 3)
    path = tmp_path / "run.h5"
    r.save(path)
    with h5py.File(path, "r") as f:
        np.testing.assert_array_equal(f["curve/stress_Pa"][()], r.curve.stress_Pa)
        np.testing.assert_array_equal(f["breaks/bond"][()], r.breaks.bond)


@pytest.mark.parametrize("args, overrides", [
    (["--set", "material.sigma_n_MPa=-1"], {"material.sigma_n_MPa": -1}),
    (["--set", "run.dt_fraction=7"], {"run.dt_fraction": 7}),
])
def test_bad_input_raises_with_the_cli_message(args, overrides):
    code, _, err = cli("run", COMPRESSION, *args, "--quiet")
    assert code == 2
    with pytest.raises(icedem.BadInput) as e:
        icedem.run(COMPRESSION, overrides)
    assert str(e.value) == cli_message(err)
    assert e.value.exit_code == 2 and isinstance(e.value, ValueError)


def test_a_bad_file_raises_with_the_cli_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('scene = "compression"\n[material]\nsigma_x = 1\n')
    code, _, err = cli("run", bad, "--quiet")
    assert code == 2
    with pytest.raises(icedem.BadInput) as e:
        icedem.run(bad)
    assert str(e.value) == cli_message(err)
    with pytest.raises(icedem.BadInput, match="sigma_x"):
        icedem.run({"material": {"sigma_x": 1}})
    with pytest.raises(icedem.BadInput, match="cannot open"):
        icedem.run(tmp_path / "missing.toml")


def test_an_unknown_override_names_the_key():
    with pytest.raises(icedem.BadInput, match="material.sigma_x"):
        icedem.run(COMPRESSION, {"material.sigma_x": 1})


def test_divergence_raises_with_the_cli_message_and_the_last_measurement():
    args = {"compression.diameter_mm": 40, "run.allow_overcritical": True, "run.dt_fraction": 1.5}
    code, out, err = cli("run", COMPRESSION, *sets(args), "--json", "--quiet")
    assert code == 3
    with pytest.raises(icedem.Diverged) as e:
        icedem.run(COMPRESSION, args)
    assert str(e.value) == cli_message(err)
    assert e.value.exit_code == 3
    assert_same_as_cli(e.value.result, out)


def test_threads_give_the_results_of_serial_runs():
    cases = [{**SMALL, "material.mu_b": mu} for mu in (0.0, 0.3)]
    serial = [icedem.run(COMPRESSION, c) for c in cases]
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(lambda c: icedem.run(COMPRESSION, c), cases))
    for a, b in zip(serial, threaded):
        assert a.peak_stress_MPa == b.peak_stress_MPa and a.steps == b.steps
        np.testing.assert_array_equal(a.curve.stress_Pa, b.curve.stress_Pa)


def test_ctrl_c_stops_a_run_and_the_next_one_runs():
    # A run far longer than the delay: the interrupt arrives while the kernel runs.
    long_run = {"compression.diameter_mm": 10, "run.max_steps": 10_000_000}
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        icedem.run(COMPRESSION, long_run)
    timer.join()
    assert icedem.run(COMPRESSION, SMALL).status == "ok"


def test_a_progress_callback_sees_the_run_and_its_exception_stops_it():
    seen = []
    r = icedem.run(COMPRESSION, SMALL, progress=seen.append, progress_interval_s=0.0)
    assert seen and seen[-1]["step"] <= r.steps
    assert max(p["peak_stress_MPa"] for p in seen) <= r.peak_stress_MPa

    def stop(p):
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        icedem.run(COMPRESSION, SMALL, progress=stop, progress_interval_s=0.0)


# A tiny random sample (as tests/small_scenes.h), on a seed no other test packs: the module keeps
# the packings it built, and a packing it already holds reports nothing.
TINY_RANDOM = {"compression.lattice": "random", "compression.diameter_mm": 12,
               "compression.a1_mm": 48, "compression.a2_mm": 48, "compression.height_mm": 72,
               "run.max_steps": 200, "imperfections.seed": 23}


def test_a_random_packing_reports_its_trials_to_the_progress_callback():
    seen = []
    with pytest.warns(icedem.IcedemWarning):  # 200 steps: no peak, as intended
        r = icedem.run(COMPRESSION, TINY_RANDOM, progress=seen.append, progress_interval_s=0.0)
    trials = [p for p in seen if "packing_trial" in p]
    # The first and the last trial (rate-limited as the CLI's stderr lines), before any step.
    assert [t["packing_trial"] for t in trials] == [1, r.packing_trials]
    assert seen.index(trials[-1]) < min(k for k, p in enumerate(seen) if "step" in p)
    first, last = trials
    assert first["state"] == "relaxed" and first["draw_fraction"] == 0.5
    assert first["line"].startswith("run compression: packing trial 1: draw 0.5000, relaxed in ")
    assert last["last"] and last["densest_relaxed"] == r.packing_draw_fraction
    assert last["line"].endswith(f"; packed at draw {r.packing_draw_fraction:.4f}")
