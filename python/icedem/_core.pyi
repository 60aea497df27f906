# Typed stub of icedem._core, the compiled part of the package (python/src/). Users call the
# icedem package (__init__.py, fully annotated); these are the functions it is built on.
from typing import Any, Callable, Dict, List, Optional, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

class NativeRun:
    """A finished forward run (icedem.RunResult holds one)."""

    def scalars(self) -> Dict[str, Any]: ...
    def curve(self) -> Dict[str, npt.NDArray[np.float64]]: ...
    def breaks(self) -> Dict[str, np.ndarray]: ...
    @property
    def config_toml(self) -> str: ...
    def save(self, path: str) -> None: ...

def run(
    config: Any,
    overrides: Any = None,
    section: str = "",
    progress: Optional[Callable[[Dict[str, Any]], None]] = None,
    progress_interval_s: float = 1.0,
    repeat: int = 1,
    realizations: int = 1,
    threads: int = 0,
) -> NativeRun: ...
def resolved_config(config: Any, overrides: Any = None, section: str = "") -> str: ...
def calibrate(
    config: Any,
    settings: Dict[str, Any],
    forward: Optional[Callable[..., Any]],
    batch: bool,
    out: str,
    restart: bool,
    validate: bool,
    posterior: bool,
    log: Optional[Callable[[str], None]],
) -> Dict[str, Any]: ...
def invert(
    pairs: Any,
    config: Any,
    settings: Dict[str, Any],
    options: Dict[str, Any],
    forward: Optional[Callable[..., Any]],
    batch: bool,
    log: Optional[Callable[[str], None]],
) -> Dict[str, Any]: ...
def validate(fitted: Any, settings: Dict[str, Any], fresh_fit: bool) -> Dict[str, Any]: ...
def calibration_toml(config: Any, settings: Dict[str, Any]) -> str: ...
def calibration_methods() -> List[str]: ...
def ice(
    temperature_C: float,
    salinity_ppt: float,
    strain_rate_1_s: float,
    ice_type: str,
    air_volume_ppt: Optional[float],
    brine_formula: str,
    extrapolate: bool,
) -> Dict[str, Any]: ...
def bohai() -> Dict[str, Any]: ...
def synthetic_pairs_csv() -> str: ...
def sweep(
    file: str,
    out: str,
    restart: bool = False,
    threads: int = 0,
    section: str = "",
    progress: Optional[Callable[[Dict[str, Any]], None]] = None,
) -> Dict[str, Any]: ...
def study(
    name: str,
    replicates: int = 0,
    group: str = "",
    cases: Sequence[str] = (),
    set: Any = None,
    section: str = "",
    threads: int = 0,
    progress: Optional[Callable[[Dict[str, Any]], None]] = None,
) -> Dict[str, Any]: ...
def resolution(
    options: Dict[str, Any], log: Optional[Callable[[str], None]] = None
) -> Dict[str, Any]: ...
def study_names() -> List[str]: ...
