"""Type stubs of the Rust extension module ``pneuma._pneuma``."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class ConfigError(ValueError):
    """A parameter, study or analysis input that cannot be used; the message is
    the CLI's (after ``error: ``)."""

    key: Optional[str]

class SolverError(RuntimeError):
    """The integrator failed (or ran out of its wall-clock budget)."""

class Simulation:
    """One step response. The arrays are None when simulated with
    ``trajectory=False`` (metrics only)."""

    columns: List[str]
    t: Optional[npt.NDArray[np.float64]]
    x: Optional[npt.NDArray[np.float64]]
    x_a: Optional[npt.NDArray[np.float64]]
    x_b: Optional[npt.NDArray[np.float64]]
    v_a: Optional[npt.NDArray[np.float64]]
    v_b: Optional[npt.NDArray[np.float64]]
    p_a1: Optional[npt.NDArray[np.float64]]
    p_a2: Optional[npt.NDArray[np.float64]]
    p_b1: Optional[npt.NDArray[np.float64]]
    p_b2: Optional[npt.NDArray[np.float64]]
    u_a: Optional[npt.NDArray[np.float64]]
    u_b: Optional[npt.NDArray[np.float64]]
    @property
    def metrics(self) -> Dict[str, Any]: ...
    @property
    def setpoint(self) -> float:
        """Setpoint r of the total position x (m)."""
        ...
    @property
    def settling_band(self) -> Optional[Tuple[float, float]]:
        """(centre, half-width) of the settling band in m, as the metrics
        measure it; None without a trajectory."""
        ...
    def to_pandas(self) -> Any: ...
    def plot(self, ax: Optional[Any] = None) -> Any:
        """Step response with setpoint and settling band on ``ax`` (or a new
        figure); returns the matplotlib Axes. Needs ``pneuma[plot]``."""
        ...

class Study:
    def __init__(self, spec: Mapping[str, Any], dir: Optional[Union[str, os.PathLike[str]]] = None) -> None: ...
    @staticmethod
    def from_toml(path: Union[str, os.PathLike[str]]) -> "Study": ...
    @staticmethod
    def from_toml_text(text: str, dir: Optional[Union[str, os.PathLike[str]]] = None) -> "Study": ...
    @property
    def name(self) -> str: ...
    @property
    def n_runs(self) -> int: ...
    @property
    def run_numbers(self) -> List[int]: ...
    @property
    def noise_conditions(self) -> int: ...
    @property
    def factors(self) -> List[str]: ...
    @property
    def toml(self) -> str: ...
    @property
    def dir(self) -> "os.PathLike[str]": ...
    @property
    def columns(self) -> List[str]: ...

class SweepResult:
    @property
    def columns(self) -> List[str]: ...
    @property
    def runs(self) -> Dict[str, Union[npt.NDArray[np.float64], List[str]]]: ...
    @property
    def analysis(self) -> Dict[str, Any]: ...
    @property
    def rows(self) -> List[List[str]]: ...
    def to_pandas(self) -> Any: ...
    def plot(self, table: str = "sn") -> Any:
        """Main effects (mean S/N or, with ``table="means"``, mean response
        per level of each factor); returns the matplotlib Figure. Needs
        ``pneuma[plot]``."""
        ...

def simulate(
    params: Optional[Union[Mapping[str, Any], str, os.PathLike[str]]] = None,
    *,
    profile: Optional[str] = None,
    t_end: Optional[float] = None,
    dt: float = 1e-3,
    trajectory: bool = True,
) -> Simulation: ...
def sweep(
    study: Study, threads: Optional[int] = None, check_full: bool = False, reuse: bool = True
) -> SweepResult: ...
def run_chunk_packed(
    study: Study, runs: Sequence[int], threads: Optional[int] = None, reuse: bool = True
) -> bytes: ...
def sweep_plan(study: Study, parts: int) -> List[List[int]]: ...
def finish_packed(
    study: Study,
    chunks: Sequence[bytes],
    threads: Optional[int] = None,
    check_full: bool = False,
    reuse: bool = True,
) -> SweepResult: ...
def analyze(
    design: str,
    responses: Any,
    sn: str = "smaller-is-better",
    factors: Optional[Sequence[str]] = None,
) -> Dict[str, Any]: ...
def orthogonal_array(name: str) -> npt.NDArray[np.int64]: ...
def designs() -> List[str]: ...

class OptimizeResult:
    """A finished search (`pneuma.optimize`)."""

    columns: List[str]
    evaluations: Dict[str, Any]
    optimum: Dict[str, Any]
    report: str
    def to_pandas(self) -> Any: ...

def optimize(
    search: Union[str, "os.PathLike[str]", Mapping[str, Any]],
    threads: Optional[int] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    resume: bool = False,
) -> OptimizeResult: ...
def sensitivity(
    file: Union[str, "os.PathLike[str]", Dict[str, Any]],
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    threads: Optional[int] = None,
    resume: bool = False,
) -> Dict[str, Any]:
    """Sobol' or Morris indices of a SENS file: keys indices (dict),
    factors, samples (ndarray rows x factors), responses (name -> ndarray),
    status, report."""
    ...
def tolerance(
    file: Union[str, "os.PathLike[str]", Dict[str, Any]],
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    threads: Optional[int] = None,
    resume: bool = False,
) -> Dict[str, Any]:
    """Monte Carlo tolerance of a TOL file: keys summary (yield, Wilson
    interval, per-metric statistics and Cpk), samples, responses, values,
    status, report."""
    ...
def sensitivity_size(text: str) -> int: ...
def sensitivity_rows(text: str, rows: Sequence[int], threads: Optional[int] = None) -> List[List[str]]: ...
def sensitivity_finish(text: str, rows: Sequence[Sequence[str]]) -> Dict[str, Any]: ...
def fit(
    spec: Union[str, os.PathLike[str], Mapping[str, Any]],
    dir: Optional[Union[str, os.PathLike[str]]] = None,
    threads: Optional[int] = None,
    out: Optional[Union[str, os.PathLike[str]]] = None,
) -> Dict[str, Any]: ...
def optimize_text(search: Union[str, "os.PathLike[str]", Mapping[str, Any]]) -> str: ...
def optimize_global_size(text: str) -> int: ...
def optimize_global_rows(text: str, indices: Sequence[int], threads: Optional[int] = None) -> List[List[str]]: ...
def optimize_seed(
    search: Union[str, "os.PathLike[str]", Mapping[str, Any]],
    out: Union[str, "os.PathLike[str]"],
    rows: Sequence[Sequence[str]],
) -> None: ...
