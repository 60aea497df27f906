"""icedem from Python: forward runs, calibrations, inversions and validations of the
bonded-particle DEM of sea ice, with NumPy arrays instead of JSON.

The functions mirror the ``icedem`` subcommands and take the same inputs:

>>> import icedem
>>> r = icedem.run("examples/compression.toml", {"material.mu_b": 0.3})
>>> r.peak_stress_MPa, r.status            # the keys of `icedem run --json`
>>> r.curve.stress_Pa                      # the load curve, NumPy arrays (SI)
>>> c = icedem.calibrate(target="bohai-mean")
>>> c.parameters["sigma_n_MPa"]
>>> icedem.sweep("examples/paper_study.toml", out="study.h5")   # resumable, as `icedem sweep`
>>> icedem.study("quasi-static", replicates=2)                   # as `icedem study NAME --json`

Configurations are a path, TOML text or a dict of sections; overrides are a dict of dotted keys
(``{"run.dt_fraction": 0.7}``) or ``--set`` strings. Failures raise :class:`BadInput` (the CLI's
exit status 2), :class:`Diverged` (3) or :class:`NotReached` (4) with the CLI's message. Runs
release the GIL (Python threads run side by side) and Ctrl-C stops them.

The module is built for one interpreter, the one CMake found (Debian's ``/usr/bin/python3`` by
default: ``PYTHONPATH=build/python /usr/bin/python3``); see python/README.md.
"""

from __future__ import annotations

import os
import sys
import warnings
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

try:
    import numpy  # noqa: F401 (the results' arrays; pybind11 imports it lazily)

    from . import _core
except ImportError as e:  # another interpreter than the one the module was built for
    from ._build import PYTHON, PYTHON_VERSION

    raise ImportError(f"icedem was built for {PYTHON} (Python {PYTHON_VERSION}), not for "
                      f"{sys.executable}: run {PYTHON}, or configure icedem with "
                      f"-DPython3_EXECUTABLE={sys.executable} ({e})") from e
from .errors import BadInput, Diverged, Error, IcedemWarning, NotReached

__version__: str = _core.__version__

__all__ = [
    "BadInput", "CalibrationResult", "Diverged", "Error", "IcedemWarning", "InvertResult",
    "NotReached", "Record", "RunResult", "ValidationResult", "bohai", "calibrate",
    "calibration_methods", "calibration_toml", "ice", "invert", "resolved_config", "run",
    "study", "study_names", "sweep", "synthetic_pairs", "target", "validate",
]

Config = Union[str, "os.PathLike[str]", Mapping[str, Any]]
Overrides = Union[Mapping[str, Any], Sequence[str], None]
Params = Dict[str, float]
ForwardResult = Union[Tuple[float, float], Mapping[str, float], None]
Forward = Callable[[Params], ForwardResult]
BatchForward = Callable[[List[Params]], Sequence[ForwardResult]]


class Record(dict):
    """A dict whose keys are also attributes (``r.status`` is ``r["status"]``)."""

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"{type(self).__name__} has no key {name!r}") from None

    def __dir__(self) -> List[str]:
        return sorted(set(super().__dir__()) | set(self.keys()))


class RunResult(Record):
    """One forward run: the keys of ``icedem run --json`` (same names and units, full precision;
    None where the CLI writes null because the key does not apply to the scene), the energy
    account, ``curve`` (time_s, displacement_m, force_N, stress_Pa, strain) and ``breaks`` (step,
    time_s, mode 0 = tension / 1 = shear, bond, position_m) as NumPy arrays."""

    scene: str
    status: str
    peak_stress_MPa: float
    peak_force_N: float
    strain_at_peak: float
    deflection_at_peak_mm: float
    modulus_GPa: float
    particles: int
    bonds: int
    broken_tension: int
    broken_shear: int
    steps: int
    message: str
    warning: str
    curve: Record
    breaks: Record

    def __init__(self, native: Any) -> None:
        super().__init__(native.scalars())
        self["curve"] = Record(native.curve())
        self["breaks"] = Record(native.breaks())
        self._native = native

    @property
    def config_toml(self) -> str:
        """The resolved configuration of the run, every key (``icedem run`` writes it into the
        result file)."""
        return self._native.config_toml

    @property
    def summary(self) -> str:
        """The text ``icedem run`` prints on stdout (an ensemble: its first run, then the
        ensemble's line)."""
        return self._native.summary

    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the result file of ``icedem run --out PATH`` (HDF5, with a .xmf beside it)."""
        self._native.save(os.fspath(path))


class CalibrationResult(Record):
    """A calibration: the keys of ``icedem calibrate --json`` (feasible, status, reason,
    parameters, achieved, relative_error, evaluations, sensitivity as NumPy arrays, ...), plus
    ``history`` (every point visited, as arrays), ``result_toml`` (the problem with
    ``[fitted]``, what :func:`validate` takes) and ``report`` (the text ``icedem calibrate``
    prints)."""

    feasible: bool
    status: str
    reason: str
    parameters: Dict[str, float]
    achieved: Dict[str, float]
    relative_error: Dict[str, float]
    history: Record
    result_toml: str
    report: str


class InvertResult(Record):
    """An inversion: the keys of ``icedem invert --json`` (pairs, feasible, checked, table,
    rows) plus ``csv``, the text ``--out`` writes."""

    rows: List[Dict[str, Any]]
    table: Dict[str, Any]
    csv: str


class ValidationResult(Record):
    """Fresh forward runs of a fitted point: rows (label, group, both scenes, errors), groups
    (mean and spread of the errors), parameters, targets, run_overrides."""

    rows: List[Dict[str, Any]]
    groups: List[Dict[str, Any]]


def _path(p: Optional[Union[str, "os.PathLike[str]"]]) -> Optional[str]:
    return None if p is None else os.path.abspath(os.fspath(p))


def run(config: Config, overrides: Overrides = None, *, section: Optional[str] = None,
        progress: Optional[Callable[[Dict[str, Any]], None]] = None,
        progress_interval_s: float = 1.0, repeat: int = 1, realizations: int = 1,
        threads: int = 0) -> RunResult:
    """One forward run of a scene, as ``icedem run CONFIG --set KEY=VALUE ...``, or an ensemble
    of seeds, as ``--repeat N`` and ``--realizations N`` (the same library calls, the same keys).

    config: a run file (``"examples/compression.toml"``), TOML text or a dict of sections.
    overrides: ``{"material.mu_b": 0.3, "run.dt_fraction": 0.7}`` or ``["material.mu_b=0.3"]``,
        applied in order after the file, as ``--set``.
    section: the section rule of both scenes (``nominal``, ``envelope``, ``tributary``), as
        ``--section``.
    progress: called about every progress_interval_s seconds with a dict (step, time_s,
        displacement_mm, stress_MPa, peak_stress_MPa, broken); an exception it raises stops
        the run and is raised here. For an ensemble it is called once per finished run with
        done, n, seed, peak_stress_MPa and status. A random packing's trials come before the
        steps as dicts of their own (packing_trial, draw_fraction, fire_iterations, state
        relaxed/jammed/quenching, densest_relaxed, last, trial_s, line: the CLI's stderr line;
        seed in an ensemble), rate-limited as the CLI's lines: the first and the last trial, and
        at most one every 10 s between. A packing this process already built reports nothing.
    repeat: N runs with the seeds seed, seed + 1, ... (``--repeat``): the keys gain ``repeat``
        (n, mean_MPa, std_MPa, values_MPa); the other keys are the first run's.
    realizations: N samples as repeat (``--realizations``), their mean reported as
        peak_stress_MPa, with peak_stress_sd_MPa, peak_stress_sem_MPa, peak_stress_cv,
        realizations and field_cv. Both need samples that differ by seed (a random packing,
        position jitter or a Weibull modulus); give one of the two.
    threads: worker threads of an ensemble (``--jobs``; 0: all cores). The results do not depend
        on it. ``curve``, ``breaks`` and :meth:`RunResult.save` are the first run's.

    Returns a :class:`RunResult`. Raises :class:`BadInput` (exit status 2: a key, type or range
    is wrong; the message is the CLI's) and :class:`Diverged` (3: the message names the step,
    ``.result`` has the last healthy measurements). A run that ended without a complete
    measurement (status ``no_peak``, or a warning) warns with :class:`IcedemWarning`, as the CLI
    does on stderr. The GIL is released while the kernel runs; Ctrl-C stops it
    (KeyboardInterrupt).
    """
    native = _core.run(config, overrides, section or "", progress, progress_interval_s, repeat,
                       realizations, threads)
    r = RunResult(native)
    if r.status == "diverged":
        raise Diverged(r.message, r)
    if r.status != "ok":
        warnings.warn(f"{r.status}: {r.message}", IcedemWarning, stacklevel=2)
    elif r.warning:
        warnings.warn(r.warning, IcedemWarning, stacklevel=2)
    return r


def resolved_config(config: Config, overrides: Overrides = None, *,
                    section: Optional[str] = None) -> str:
    """The configuration :func:`run` would use, every key written out (TOML text)."""
    return _core.resolved_config(config, overrides, section or "")


def _constraint(value: Union[str, Tuple[str, float], None], settings: Dict[str, Any]) -> None:
    if value is None:
        return
    if isinstance(value, tuple):
        name, v = value
    else:
        name, _, text = value.partition("=")
        v = None
        if text:
            try:
                v = float(text)
            except ValueError:
                raise BadInput(f"calibrate: --constraint {value}: the value is not a number") from None
    if name not in ("alpha", "mu_b", "none"):
        raise BadInput(f"calibrate: --constraint {value}: expected alpha=VALUE, mu_b=VALUE or "
                       "none (e.g. alpha=1)")
    settings["constraint.fix"] = name
    if name != "none":
        settings["constraint.value"] = float(v if v is not None else (1.0 if name == "alpha" else 0.0))


def _scene_settings(settings: Dict[str, Any], compression: Any, bending: Any,
                    set: Overrides, section: Optional[str]) -> None:
    if compression is not None:
        settings["scenes.compression"] = _path(compression)
    if bending is not None:
        settings["scenes.bending"] = _path(bending)
    if set:
        settings["scenes.set+"] = set
    if section is not None:
        settings["scenes.section"] = section


def calibrate(config: Optional[Config] = None, *, target: Optional[str] = None,
              sigma_c: Optional[float] = None, sigma_f: Optional[float] = None,
              ratio: Optional[float] = None, ice: Optional[Mapping[str, Any]] = None,
              constraint: Union[str, Tuple[str, float], None] = None,
              method: Optional[str] = None, start: Optional[str] = None,
              max_evaluations: Optional[int] = None, tolerance: Optional[float] = None,
              scatter: Optional[float] = None, threads: Optional[int] = None,
              compression: Optional[Union[str, "os.PathLike[str]"]] = None,
              bending: Optional[Union[str, "os.PathLike[str]"]] = None,
              set: Overrides = None, section: Optional[str] = None,
              replicas: Optional[Sequence[float]] = None, sensitivity: Optional[bool] = None,
              settings: Optional[Mapping[str, Any]] = None,
              forward: Optional[Union[Forward, BatchForward]] = None, batch: bool = False,
              out: Optional[Union[str, "os.PathLike[str]"]] = None, restart: bool = False,
              validate: bool = False, posterior: bool = False,
              realizations: Optional[int] = None, spheres_across: Optional[float] = None,
              modulus: Optional[float] = None, log: Optional[Callable[[str], None]] = None,
              check: bool = True,
              table: Optional[Union[str, "os.PathLike[str]"]] = None) -> CalibrationResult:
    """Bond parameters (sigma_n^b, alpha, mu_b) that reproduce target strengths, as
    ``icedem calibrate``: the same calls (cal::load_problem, cal::open_journal, cal::solve), so
    the same methods, journal, resume, result record and errors.

    config: a calibration file (``examples/calibrate.toml``), TOML text, a dict of sections, or
        None for the defaults. The keywords go on top of it as the CLI's options do on top of
        its file: target (``"bohai-mean"``, ``"bohai-max"``; resets explicit targets), sigma_c,
        sigma_f [MPa], ratio, ice (a dict of :func:`ice` arguments: its sigma_c and sigma_f),
        constraint (``"alpha=1"``, ``"mu_b=0.2"``, ``"none"`` or ``("mu_b", 0.2)``), method,
        start, max_evaluations, tolerance, scatter, threads, compression and bending (base run
        files), set (overrides of both run files, appended to the file's), section, replicas
        (time-step fractions each point is the mean over), sensitivity. settings: any other
        key of the calibration file, dotted (``{"method.fd_step": 0.1}``).
    forward: your own forward model instead of icedem's DEM. Called with the parameters as a
        dict (sigma_n_MPa, sigma_s_MPa, alpha, mu_b) it returns (sigma_c_MPa, sigma_f_MPa), a
        dict with those keys, or None for a point it cannot run; with batch=True it takes the
        list of a batch's dicts and returns a list of results. Batches call it from up to
        ``threads`` threads (each holding the GIL while in Python). An exception it raises
        stops the calibration and is raised here. Bond conventions differ between codes, so
        this is how another code's model (YADE, LAMMPS, PFC) or a surrogate is calibrated.
    out: journal and result file (HDF5), resumed when it holds the same problem (restart
        discards it); None: no file (the CLI's default names a file after the targets).
    validate: forward-validate the fit (fresh DEM runs, the file's [validate]), into
        ``result.validation`` (for an ensemble also ``result.fresh_seeds``), as ``--validate``.
    posterior: the posterior around the fit, into ``result.posterior``, as ``--posterior``.
    realizations: random-packing samples per point (``--realizations``); spheres_across: the
        scenes' resolution h / D (``--spheres-across``); modulus: a target Young's modulus of
        the ice [GPa], fitted first through the particle E (``--modulus-GPa``).
    log: called with each progress line (the CLI's stderr lines), the random packings' trials
        among them ("compression seed 3: packing trial 2: draw 0.6125, relaxed in 1,386 FIRE
        iterations", rate-limited as on the CLI's stderr).
    table: a response table of ``icedem table`` on the same scenes and constraint: the
        calibration starts at its answer for the targets (``--table``).
    check: raise :class:`NotReached` (exit status 4) when the targets are not reached; with
        check=False the result says so in ``feasible`` and ``status``.

    Raises :class:`BadInput` with the CLI's message for bad input. Ctrl-C stops it after the
    forward runs in flight (they are in the journal when ``out`` is given).
    """
    s: Dict[str, Any] = {}
    if target is not None:
        s.update({"targets.dataset": target, "targets.sigma_c_MPa": 0.0,
                  "targets.sigma_f_MPa": 0.0, "targets.ratio": 0.0})
    if ice is not None:
        t = globals()["ice"](**ice)
        s.update({"targets.dataset": "", "targets.sigma_c_MPa": t["sigma_c_MPa"],
                  "targets.sigma_f_MPa": t["sigma_f_MPa"], "targets.ratio": 0.0})
    for key, v in (("targets.sigma_c_MPa", sigma_c), ("targets.sigma_f_MPa", sigma_f),
                   ("targets.ratio", ratio), ("method.name", method), ("method.start", start),
                   ("method.max_evaluations", max_evaluations),
                   ("method.rel_tolerance", tolerance), ("targets.scatter", scatter),
                   ("method.threads", threads), ("method.sensitivity", sensitivity),
                   ("targets.modulus_GPa", modulus), ("scenes.realizations", realizations),
                   ("scenes.spheres_across", spheres_across)):
        if v is not None:
            s[key] = float(v) if key.startswith("targets.") or key == "scenes.spheres_across" else v
    if replicas is not None:
        s["scenes.replica_dt_fractions"] = [float(x) for x in replicas]
    _constraint(constraint, s)
    _scene_settings(s, compression, bending, set, section)
    s.update(settings or {})
    r = CalibrationResult(_core.calibrate(config, s, forward, batch, os.fspath(out) if out else "",
                                          restart, validate, posterior,
                                          os.fspath(table) if table else "", log))
    r["history"] = Record(r["history"])
    if check and not r.feasible:
        raise NotReached(f"calibrate: targets not reached ({r.status}): {r.reason}", r)
    return r


def calibration_toml(config: Optional[Config] = None, *,
                     settings: Optional[Mapping[str, Any]] = None) -> str:
    """The resolved calibration file, every key with its value (as ``icedem calibrate
    --print-config``): config with settings (dotted keys) on top."""
    return _core.calibration_toml(config, dict(settings or {}))


def calibration_methods() -> List[str]:
    """The methods :func:`calibrate` accepts (``scaling`` and the optimisers)."""
    return list(_core.calibration_methods())


def invert(pairs: Union[str, "os.PathLike[str]", Iterable[Any]], *,
           calibration: Optional[Config] = None,
           constraint: Union[str, Tuple[str, float], None] = None,
           range: Optional[Tuple[float, float]] = None, table_points: int = 6,
           reference_sigma_n: float = 0.0, check: Union[str, int] = "all", polish: int = 2,
           tolerance: float = 0.01,
           compression: Optional[Union[str, "os.PathLike[str]"]] = None,
           bending: Optional[Union[str, "os.PathLike[str]"]] = None, set: Overrides = None,
           section: Optional[str] = None, threads: int = 1,
           forward: Optional[Union[Forward, BatchForward]] = None, batch: bool = False,
           log: Optional[Callable[[str], None]] = None,
           confined: Optional[Union[str, "os.PathLike[str]"]] = None) -> InvertResult:
    """Many measured (sigma_c, sigma_f) pairs to bond parameters at once, sharing forward runs,
    as ``icedem invert`` (cal::invert_rows).

    pairs: a CSV path (columns sigma_c_MPa, sigma_f_MPa, optionally id and sigma_confined_MPa),
        a sequence of (sigma_c_MPa, sigma_f_MPa[, id]) tuples or of dicts with those keys, an
        n x 2 NumPy array, or a pandas DataFrame with those columns. A row with a
        sigma_confined_MPa (not None or NaN) is calibrated with three targets, nothing fixed,
        on the confined prism of ``confined`` (``--confined``; default the calibration's
        scenes.confined, else examples/confined.toml); its row gains three_targets,
        sigma_confined_MPa, achieved_sigma_confined_MPa and err_sigma_confined. Such rows need
        the DEM forward (not ``forward``).
    calibration: a calibration file, text or dict for the scenes, overrides, constraint and
        bounds. constraint: ``"alpha=1"`` (the default: mu_b is tabulated) or ``"mu_b=V"``;
        ``"none"`` only when every row has a sigma_confined_MPa.
    check: ``"all"``, ``"none"`` or a number of spread pairs to forward-check.
    forward, batch: your own forward model, as in :func:`calibrate`. log: called with each
    progress line, the random packings' trials among them (as in :func:`calibrate`).
    The other keywords are the CLI's flags. Raises :class:`BadInput` for bad input.
    """
    s: Dict[str, Any] = {}
    if constraint is not None:
        _constraint(constraint, s)
    _scene_settings(s, compression, bending, set, section)
    if confined is not None:
        s["scenes.confined"] = _path(confined)
    if check == "all":
        n = -1
    elif check == "none":
        n = 0
    elif isinstance(check, int) and check >= 0:
        n = check
    else:
        raise BadInput(f"invert: --check {check}: expected all, none or a count")
    options: Dict[str, Any] = {"table_points": table_points, "reference_sigma_n": reference_sigma_n,
                               "check": n, "polish": polish, "tolerance": tolerance,
                               "threads": threads}
    if range is not None:
        options["range"] = list(range)
    if hasattr(pairs, "to_dict") and not isinstance(pairs, Mapping):
        pairs = pairs.to_dict("records")  # a pandas DataFrame: one dict per row
    if not isinstance(pairs, (str, os.PathLike)):
        pairs = list(pairs)
    return InvertResult(_core.invert(pairs, calibration, s, options, forward, batch, log))


def validate(fitted: Union[Config, CalibrationResult], *, target: Optional[str] = None,
             sigma_c: Optional[float] = None, sigma_f: Optional[float] = None,
             dt_fractions: Optional[Sequence[float]] = None,
             speed_factors: Optional[Sequence[float]] = None,
             diameter_factors: Optional[Sequence[float]] = None, seeds: Optional[int] = None,
             jitter: Optional[float] = None, set: Overrides = None,
             section: Optional[str] = None) -> ValidationResult:
    """Fresh forward runs of fitted parameters, as ``icedem validate`` (cal::run_validation):
    the fit itself, then the perturbed runs (time-step fractions, loading speeds, particle
    sizes, seeded repeats) with their errors against the targets.

    fitted: a :class:`CalibrationResult`, a calibration result file (.h5), or a calibration
        file, text or dict with a [fitted] section. The keywords are the CLI's flags.
    Raises :class:`BadInput` (no fitted parameters, bad keys) and :class:`Diverged` when a run
    diverged (``.result`` holds the report).
    """
    if isinstance(fitted, CalibrationResult):
        fitted = fitted.result_toml
    elif isinstance(fitted, os.PathLike):
        fitted = os.fspath(fitted)
    s: Dict[str, Any] = {}
    if target is not None:
        s.update({"targets.dataset": target, "targets.sigma_c_MPa": 0.0,
                  "targets.sigma_f_MPa": 0.0, "targets.ratio": 0.0})
    if sigma_c is not None:
        s["targets.sigma_c_MPa"] = float(sigma_c)
    if sigma_f is not None:
        s["targets.sigma_f_MPa"] = float(sigma_f)
    for key, v in (("validate.dt_fractions", dt_fractions),
                   ("validate.speed_factors", speed_factors),
                   ("validate.diameter_factors", diameter_factors)):
        if v is not None:
            s[key] = [float(x) for x in v]
    if seeds is not None:
        s["validate.seeds"] = seeds
    if jitter is not None:
        s["validate.position_jitter"] = float(jitter)
    _scene_settings(s, None, None, set, section)
    r = ValidationResult(_core.validate(fitted, s, True))
    if "diverged" in r:
        raise Diverged(r["diverged"], r)
    return r


def sweep(file: Union[str, "os.PathLike[str]"], *, out: Union[str, "os.PathLike[str]"],
          restart: bool = False, threads: int = 0, section: Optional[str] = None,
          progress: Optional[Callable[[Dict[str, Any]], None]] = None) -> Record:
    """The product of a sweep file's axes run into a crash-safe HDF5 table, as ``icedem sweep
    FILE --out OUT`` (study::load_sweep, study::run_sweep_table): the same table, cell for cell
    but the wall time, and the keys of ``icedem sweep --json``: sweep, runs, points, scenes,
    resumed, ran, failed, complete, wall_s, out, fingerprint, failures (one line per failed run;
    a failed run is a row with its status, not an exception).

    out: the table; one of the same sweep is resumed (its runs are not run again), one of
        another sweep is refused with :class:`BadInput` unless restart (``--restart``) discards
        it. threads: worker threads (``--jobs``; 0: all cores). section: both scenes' section
        rule (``--section``). progress: called before the first run and after each with a dict
        (total, done, resumed, failed, running, elapsed_s, eta_s, status); an exception it raises
        stops the sweep (the finished runs stay in the table) and is raised here. A random
        packing's trials come as dicts with packing_trial (see :func:`run`), run, scene and
        seed.

    Raises :class:`BadInput` with the CLI's message for a bad sweep file or output. Ctrl-C stops
    it; the table keeps every finished run and a second call resumes it.
    """
    return Record(_core.sweep(os.fspath(file), os.fspath(out), restart, threads, section or "",
                              progress))


def study_names() -> List[str]:
    """The built-in case studies :func:`study` runs (study/studies/NAME.toml)."""
    return list(_core.study_names())


def study(name: str, *, replicates: Optional[int] = None, group: Optional[str] = None,
          cases: Optional[Sequence[str]] = None, set: Overrides = None,
          section: Optional[str] = None, threads: int = 0,
          progress: Optional[Callable[[Dict[str, Any]], None]] = None,
          spheres_across: Optional[Sequence[float]] = None,
          calibration: Optional[Union[str, "os.PathLike[str]"]] = None,
          target: Optional[str] = None, sigma_c: Optional[float] = None,
          sigma_f: Optional[float] = None,
          compression: Optional[Union[str, "os.PathLike[str]"]] = None,
          bending: Optional[Union[str, "os.PathLike[str]"]] = None,
          max_evaluations: Optional[int] = None, realizations: Optional[int] = None,
          journals: Optional[str] = None, cold_starts: bool = False,
          log: Optional[Callable[[str], None]] = None) -> Record:
    """A built-in study, as ``icedem study NAME --json``, through the same library calls.

    The case studies (:func:`study_names`: study::select_cases, run_cases, case_report) return
    study, description, replicates, cases (one Record per case: group, label, scene, reference,
    mean_MPa, std_MPa, relative_to_reference, steps, wall_s, cpu_s, failed, message,
    values_MPa, sections), size_laws (particle-size) and sections_csv (the text of
    ``--sections-csv``). replicates: runs per case (``--replicates``, 1 to 64; default the
    study's). group, cases: only this group, only these labels (``--group``, ``--case``).
    threads: ``--jobs`` (0: all cores; the results do not depend on it). progress: called after
    each run with done, total, group, label, peak_stress_MPa, status, and with a random
    packing's trials as dicts with packing_trial (see :func:`run`), group, label and seed.

    ``"resolution"`` (study::run_resolution) calibrates the same targets at each h / D of
    spheres_across (default 10, 15, 20) and returns spheres_across, fits, laws, transfer (gaps
    as fractions) and csv (the text of ``--csv``). calibration, target, sigma_c, sigma_f,
    compression, bending, max_evaluations, realizations, journals and cold_starts are its
    flags (each size after the first starts at the previous size's fit unless cold_starts; a
    fit's start says which); log is
    called with each progress line (the packings' trials among them). Ctrl-C is seen when it ends (journals keep each size).

    set: overrides of every case or both run files (``--set``), section: both scenes' section
    rule (``--section``). Raises :class:`BadInput` with the CLI's message for an unknown study,
    a selection that matches no case, a bad override or (resolution) no targets.
    """
    if name == "resolution":
        for flag, v in (("replicates", replicates), ("group", group), ("cases", cases),
                        ("threads", threads or None), ("progress", progress)):
            if v is not None:
                raise BadInput(f"study resolution: {flag} applies to the case studies only "
                               "(each calibration runs its forward runs two at a time); drop it")
        options = {"spheres_across": None if spheres_across is None
                   else [float(x) for x in spheres_across],
                   "calibration": calibration and os.fspath(calibration),
                   "target": target, "sigma_c": sigma_c, "sigma_f": sigma_f,
                   "compression": compression and os.fspath(compression),
                   "bending": bending and os.fspath(bending), "max_evaluations": max_evaluations,
                   "realizations": realizations, "journals": journals,
                   "cold_starts": bool(cold_starts), "set": set,
                   "section": section}
        return Record(_core.resolution(options, log))
    if replicates is not None and not 1 <= replicates <= 64:
        raise BadInput(f"study: --replicates {replicates}: allowed: 1 to 64")
    r = Record(_core.study(name, replicates or 0, group or "", list(cases or []), set,
                           section or "", threads, progress))
    r["cases"] = [Record(c) for c in r["cases"]]
    return r


def ice(temperature_C: float, salinity_ppt: float, strain_rate_1_s: float = 1e-3, *,
        ice_type: str = "granular", air_volume_ppt: Optional[float] = None,
        brine_formula: str = "auto", extrapolate: bool = False) -> Record:
    """Brine volume, sigma_c, sigma_f and their ratio from the generic published relations
    (Timco & Frederking 1990, Timco & O'Brien 1994; not fits to Bohai Sea ice), as
    ``icedem ice --json``. Raises :class:`BadInput` outside a relation's fitted range (unless
    extrapolate) or the physical domain."""
    return Record(_core.ice(temperature_C, salinity_ppt, strain_rate_1_s, ice_type,
                            air_volume_ppt, brine_formula, extrapolate))


def bohai() -> Record:
    """The Bohai Sea ice statistics the paper calibrates against (datasets/bohai/bohai.toml):
    provenance, specimen sizes, and ``targets`` (bohai-mean, bohai-max)."""
    return Record(_core.bohai())


def target(name: str) -> Record:
    """One calibration target of the Bohai dataset: ``"bohai-mean"`` or ``"bohai-max"``
    (sigma_c_MPa, sigma_f_MPa, ratio, sample counts, source)."""
    targets = _core.bohai()["targets"]
    if name not in targets:
        raise BadInput(f"unknown target {name!r}; known: {', '.join(sorted(targets))}")
    return Record(targets[name])


def synthetic_pairs() -> List[Record]:
    """The synthetic (sigma_c, sigma_f) pairs of datasets/examples/pairs_synthetic.csv (from the
    generic ice relations), one Record per row; :func:`invert` takes them as they are."""
    lines = _core.synthetic_pairs_csv().strip().splitlines()
    header = lines[0].split(",")
    rows = []
    for line in lines[1:]:
        values = line.split(",")
        row = Record()
        for k, v in zip(header, values):
            try:
                row[k] = float(v)
            except ValueError:
                row[k] = v
        rows.append(row)
    return rows
