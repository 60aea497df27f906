"""icedem.validate: fresh DEM runs of a fitted point, the first the fit itself, equal to
icedem.run of both scenes with the run_overrides it reports; and its bad input."""

import pytest

import icedem
from conftest import EXAMPLES, SMALL_BOTH

FITTED = {"targets": {"dataset": "bohai-mean"},
          "scenes": {"compression": str(EXAMPLES / "compression.toml"),
                     "bending": str(EXAMPLES / "bending.toml"), "set": SMALL_BOTH},
          "fitted": {"sigma_n_MPa": 0.4, "alpha": 1.0, "mu_b": 0.3}}


def test_the_fresh_fit_row_is_the_run_of_its_overrides():
    v = icedem.validate(FITTED, dt_fractions=[])
    assert [r["label"] for r in v.rows] == ["as fitted (fresh run)"]
    row = v.rows[0]
    c = icedem.run(EXAMPLES / "compression.toml", v.run_overrides)
    b = icedem.run(EXAMPLES / "bending.toml", v.run_overrides)
    assert row["compression"]["peak_stress_MPa"] == c.peak_stress_MPa
    assert row["bending"]["peak_stress_MPa"] == b.peak_stress_MPa
    target = icedem.target("bohai-mean")
    assert row["err_sigma_c"] == pytest.approx(c.peak_stress_MPa / target.sigma_c_MPa - 1)
    assert v.parameters["mu_b"] == 0.3


def test_validate_without_fitted_parameters_is_bad_input():
    with pytest.raises(icedem.BadInput, match="no fitted parameters"):
        icedem.validate({"targets": {"dataset": "bohai-mean"}})


def test_a_confined_target_runs_and_judges_the_confined_prism():
    three = {**FITTED, "targets": {"dataset": "bohai-mean", "sigma_confined_MPa": 4.0}}
    v = icedem.validate(three, dt_fractions=[])
    row = v.rows[0]
    k = icedem.run(EXAMPLES / "confined.toml", v.run_overrides)
    assert row["confined"]["peak_stress_MPa"] == k.peak_stress_MPa
    assert row["err_sigma_confined"] == pytest.approx(k.peak_stress_MPa / 4.0 - 1)
    assert "mean_err_sigma_confined" in v.groups[0]
    assert "confined" not in icedem.validate(FITTED, dt_fractions=[]).rows[0]
