"""icedem.run(repeat=, realizations=): the same ensemble as `icedem run --repeat N` and
`--realizations N --json` to the last digit (mean, sd, sem, CV, repeat.values_MPa), the
statistics consistent with the values, threads not changing them, and the CLI's bad-input
messages."""

import math
import statistics

import pytest

import icedem
from conftest import EXAMPLES, assert_same_as_cli, cli, cli_message, without_wall

COMPRESSION = EXAMPLES / "compression.toml"
# A 40 mm sample whose seeds differ (position jitter): 32 particles, a fraction of a second each.
JITTERED = {"compression.diameter_mm": 40, "imperfections.position_jitter": 0.05}
SETS = ["--set", "compression.diameter_mm=40", "--set", "imperfections.position_jitter=0.05"]


def test_realizations_equal_the_cli_json():
    code, out, err = cli("run", COMPRESSION, *SETS, "--realizations", 3, "--jobs", 2, "--json",
                         "--quiet")
    assert code == 0, err
    r = icedem.run(COMPRESSION, JITTERED, realizations=3, threads=2)
    expected = assert_same_as_cli(r, out)
    assert {"peak_stress_sd_MPa", "peak_stress_sem_MPa", "peak_stress_cv", "field_cv",
            "repeat"} <= set(expected)
    values = r.repeat["values_MPa"]
    assert len(values) == r.realizations == 3
    # The strength of an ensemble is its mean; sd, sem and CV are those of the values.
    assert r.peak_stress_MPa == pytest.approx(statistics.fmean(values), rel=1e-14)
    assert r.peak_stress_sd_MPa == pytest.approx(statistics.stdev(values), rel=1e-12)
    assert r.peak_stress_sem_MPa == pytest.approx(r.peak_stress_sd_MPa / math.sqrt(3), rel=1e-12)
    assert r.peak_stress_cv == pytest.approx(r.peak_stress_sd_MPa / r.peak_stress_MPa, rel=1e-12)
    assert len(set(values)) == 3  # the seeds draw different samples


def test_repeat_equals_the_cli_json_and_keeps_the_first_run_as_the_strength():
    code, out, err = cli("run", COMPRESSION, *SETS, "--repeat", 2, "--json", "--quiet")
    assert code == 0, err
    r = icedem.run(COMPRESSION, JITTERED, repeat=2, threads=1)
    expected = assert_same_as_cli(r, out)
    assert "realizations" not in expected and "realizations" not in r
    assert r.peak_stress_MPa == r.repeat["values_MPa"][0]
    single = icedem.run(COMPRESSION, JITTERED)
    assert single.peak_stress_MPa == r.peak_stress_MPa and "repeat" not in single


def test_an_ensembles_summary_is_the_cli_text():
    code, out, err = cli("run", COMPRESSION, *SETS, "--realizations", 3, "--quiet")
    assert code == 0, err
    r = icedem.run(COMPRESSION, JITTERED, realizations=3)
    assert "\n  seeds            3, mean " in r.summary
    assert without_wall(r.summary) == without_wall(out)


def test_threads_do_not_change_an_ensemble():
    serial = icedem.run(COMPRESSION, JITTERED, realizations=3, threads=1)
    parallel = icedem.run(COMPRESSION, JITTERED, realizations=3, threads=3)
    assert serial.repeat["values_MPa"] == parallel.repeat["values_MPa"]
    assert serial.peak_stress_MPa == parallel.peak_stress_MPa


def test_progress_sees_each_run_of_an_ensemble():
    seen = []
    icedem.run(COMPRESSION, JITTERED, repeat=3, threads=2, progress=seen.append)
    assert sorted(p["done"] for p in seen) == [1, 2, 3]
    assert sorted(p["seed"] for p in seen) == [1, 2, 3]  # the file's seed 1, then 2 and 3
    assert all(p["n"] == 3 and p["status"] == "ok" for p in seen)


@pytest.mark.parametrize("args, kwargs", [
    (["--repeat", 2, "--realizations", 2], {"repeat": 2, "realizations": 2}),
    (["--realizations", 2], {"realizations": 2}),  # a perfect lattice repeats itself
])
def test_bad_ensembles_raise_with_the_cli_message(args, kwargs):
    code, _, err = cli("run", COMPRESSION, "--set", "compression.diameter_mm=40", *args, "--quiet")
    assert code == 2
    with pytest.raises(icedem.BadInput) as e:
        icedem.run(str(COMPRESSION), {"compression.diameter_mm": 40}, **kwargs)
    assert str(e.value) == cli_message(err)
    assert e.value.exit_code == 2
