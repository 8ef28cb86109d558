"""Type stubs of the arthro extension module (units in the docstrings: Hz, deg, mm, N, N*m, MPa)."""

import os
from typing import Any, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
Pose = Union[Mapping[str, float], Sequence[float]]
PathLike = Union[str, "os.PathLike[str]"]

class ArthroError(ValueError):
    """An error reported by the arthro library, with the Rust message."""

# signal (equal to scipy.signal)

@overload
def butter(
    order: int,
    cutoff: float,
    fs: float,
    btype: Literal["low", "lowpass", "high", "highpass"] = "low",
    output: Literal["sos"] = "sos",
) -> FloatArray:
    """Butterworth design: an (n_sections, 6) SOS array (cutoff and fs in Hz)."""

@overload
def butter(
    order: int,
    cutoff: float,
    fs: float,
    btype: Literal["low", "lowpass", "high", "highpass"] = "low",
    *,
    output: Literal["ba"],
) -> Tuple[FloatArray, FloatArray]:
    """Butterworth design as a transfer function (b, a)."""

def sosfilt(sos: ArrayLike, x: ArrayLike) -> FloatArray:
    """Causal filtering by second-order sections from rest (scipy.signal.sosfilt)."""

def lfilter(b: ArrayLike, a: ArrayLike, x: ArrayLike) -> FloatArray:
    """Causal filtering by a transfer function from rest (scipy.signal.lfilter)."""

def sosfiltfilt(
    sos: ArrayLike,
    x: ArrayLike,
    padtype: Optional[Literal["odd", "even", "constant"]] = "odd",
    padlen: Optional[int] = None,
) -> FloatArray:
    """Zero-phase filtering by second-order sections (scipy.signal.sosfiltfilt)."""

def filtfilt(
    b: ArrayLike,
    a: ArrayLike,
    x: ArrayLike,
    padtype: Optional[Literal["odd", "even", "constant"]] = "odd",
    padlen: Optional[int] = None,
) -> FloatArray:
    """Zero-phase filtering by a transfer function (scipy.signal.filtfilt, method="pad")."""

def welch(
    x: ArrayLike,
    fs: float,
    window: Literal["hann", "boxcar"] = "hann",
    nperseg: Optional[int] = None,
    noverlap: Optional[int] = None,
    nfft: Optional[int] = None,
    detrend: Union[Literal["constant", "linear"], Literal[False]] = "constant",
    scaling: Literal["density", "spectrum"] = "density",
) -> Tuple[FloatArray, FloatArray]:
    """Welch PSD: (f in Hz, Pxx in unit^2/Hz or unit^2) (scipy.signal.welch)."""

def periodogram(
    x: ArrayLike,
    fs: float,
    window: Literal["boxcar", "hann"] = "boxcar",
    nfft: Optional[int] = None,
    detrend: Union[Literal["constant", "linear"], Literal[False]] = "constant",
    scaling: Literal["density", "spectrum"] = "density",
) -> Tuple[FloatArray, FloatArray]:
    """Periodogram: (f in Hz, Pxx in unit^2/Hz or unit^2) (scipy.signal.periodogram)."""

# contact

Law = Literal["linear", "fregly", "log"]

class Compartment:
    """One compartment's share of a contact result."""

    @property
    def force_N(self) -> FloatArray: ...
    @property
    def axial_force_N(self) -> float: ...
    @property
    def cop_mm(self) -> Optional[FloatArray]: ...
    @property
    def area_mm2(self) -> float: ...
    @property
    def peak_pressure_MPa(self) -> float: ...
    @property
    def active_elements(self) -> int: ...

class ContactResult:
    """The contact at one pose (wrench of the femur on the tibial component, tibial frame)."""

    @property
    def force_N(self) -> FloatArray:
        """Force, N, shape (3,); z negative in compression."""
    @property
    def moment_Nm(self) -> FloatArray:
        """Moment about the tibial origin, N*m, shape (3,)."""
    @property
    def cop_mm(self) -> Optional[FloatArray]:
        """Centre of pressure, mm, shape (3,); None without contact."""
    @property
    def area_mm2(self) -> float: ...
    @property
    def peak_pressure_MPa(self) -> float: ...
    @property
    def axial_force_N(self) -> float: ...
    @property
    def active_elements(self) -> int: ...
    @property
    def energy_Nmm(self) -> float: ...
    @property
    def pressure_MPa(self) -> FloatArray:
        """Pressure of every insert element, MPa, shape (n_elements,)."""
    @property
    def depth_mm(self) -> FloatArray:
        """Depth of every insert element, mm; -inf outside the search window."""
    @property
    def medial(self) -> Compartment: ...
    @property
    def lateral(self) -> Compartment: ...
    def to_dict(self) -> dict:
        """The keys and units of `arthro contact --json`, plus pressure_MPa and depth_mm."""

class ContactModel:
    """Elastic-foundation contact of a rigid femoral surface on an insert layer (mm, N, MPa)."""

    @staticmethod
    def from_preset(
        name: Literal["ultra-congruent", "cruciate-retaining"],
        law: Law = "linear",
        modulus: float = 463.0,
        poisson: float = 0.46,
        element_size: Optional[float] = None,
        window: float = 3.0,
    ) -> "ContactModel":
        """A parametric implant (modulus in MPa, element_size and window in mm)."""
    @staticmethod
    def from_stl(
        femur: PathLike,
        insert: PathLike,
        units: Literal["m", "mm"],
        law: Law = "linear",
        modulus: float = 463.0,
        poisson: float = 0.46,
        thickness: float = 6.0,
        window: float = 3.0,
    ) -> "ContactModel":
        """Two STL surfaces on a uniform layer (modulus in MPa, thickness and window in mm)."""
    def evaluate(self, pose: Pose) -> ContactResult:
        """The contact at a pose: fe, aa, ie in degrees; ml, ap, si in mm."""
    @property
    def n_elements(self) -> int: ...
    @property
    def element_centroids_mm(self) -> FloatArray: ...
    @property
    def element_areas_mm2(self) -> FloatArray: ...
    @property
    def element_thickness_mm(self) -> FloatArray: ...

# simulation

ScenarioArg = Union[
    Literal["lc", "dc", "ldcs", "fregly-displacement", "fregly-load"],
    PathLike,
    Mapping[str, Mapping[str, Union[str, float]]],
]

def simulate(
    model: Union[ContactModel, PathLike],
    trial: Union[PathLike, Mapping[str, ArrayLike]],
    scenario: ScenarioArg,
    start: Optional[Pose] = None,
    as_frame: Optional[bool] = None,
) -> "Union[dict[str, FloatArray], pandas.DataFrame]":  # noqa: F821
    """A trial frame by frame; the columns of `arthro simulate`'s output, with status."""

# OpenSim models (SI units: m, rad, N, N*m)

class OsimModel:
    """An OpenSim .osim model as arthro reads it."""

    def __init__(self, path: PathLike) -> None: ...
    @property
    def coordinate_names(self) -> list[str]: ...
    @property
    def path_names(self) -> list[str]: ...
    @property
    def muscle_names(self) -> list[str]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def not_understood(self) -> list[str]: ...
    def default_coordinates(self) -> FloatArray:
        """The coordinates' defaults (rad or m), in coordinate_names order."""
    def paths(
        self, q: ArrayLike, moment_arms: Sequence[str] = ...
    ) -> tuple[FloatArray, dict[str, FloatArray]]:
        """Path lengths (m) and moment arms about the named coordinates at pose q."""
    def path_tables(
        self, coordinates: PathLike, moment_arms: Sequence[str] = ...
    ) -> dict[str, Any]:
        """`arthro model paths`: {"lengths": {...}, "moment_arms": {coord: {...}}}."""
    def inverse_dynamics(
        self,
        coordinates: PathLike,
        external_loads: Optional[PathLike] = None,
        lowpass_hz: Optional[float] = None,
        start: Optional[float] = None,
        end: Optional[float] = None,
        include_forces: bool = False,
    ) -> dict[str, FloatArray]:
        """`arthro model id`: time_s and <coordinate>_moment (N*m) / _force (N)."""

def comak(
    settings: PathLike,
    start: Optional[float] = None,
    stop: Optional[float] = None,
    max_iterations: Optional[int] = None,
    physiological_muscles: bool = False,
) -> dict[str, Any]:
    """An OpenSim-JAM COMAKTool settings file solved as `arthro comak` does (no files written):
    per-frame convergence, activations, muscle forces (N), reserves, coordinates, contact."""
