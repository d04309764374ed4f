"""Type stub of turbojav_core (pybind11). SI units; angles in degrees at the interface."""
from os import PathLike
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
ArrayF = npt.NDArray[np.float64]
PathArg = Union[str, PathLike]

class DataError(RuntimeError):
    """A file's content is unusable; names the file and line."""
    file: str
    line: int

class SolverError(RuntimeError):
    """A numerical solver gave up."""
    flag: int
    t_s: float

class AeroTable:
    def __init__(self, alpha_deg: Sequence[float], cd: Sequence[float], cl: Sequence[float],
                 cm: Sequence[float], dcd_dlnre: Optional[Sequence[float]] = None,
                 dcl_dlnre: Optional[Sequence[float]] = None,
                 dcm_dlnre: Optional[Sequence[float]] = None, re_ref: float = 0.0) -> None: ...
    @staticmethod
    def from_arrays(alpha_deg: Sequence[float], cd: Sequence[float], cl: Sequence[float],
                    cm: Sequence[float], dcd_dlnre: Optional[Sequence[float]] = None,
                    dcl_dlnre: Optional[Sequence[float]] = None,
                    dcm_dlnre: Optional[Sequence[float]] = None, re_ref: float = 0.0) -> AeroTable: ...
    @staticmethod
    def from_csv(path: PathArg) -> AeroTable: ...
    @staticmethod
    def default() -> AeroTable: ...
    def evaluate(self, alpha_deg: npt.ArrayLike, re: npt.ArrayLike = 0.0) -> Tuple[ArrayF, ArrayF, ArrayF]:
        """(cd, cl, cm) at alpha_deg [deg], Reynolds number re [-] (0 = ignore slopes)."""
    def __call__(self, alpha_deg: npt.ArrayLike, re: npt.ArrayLike = 0.0) -> Tuple[ArrayF, ArrayF, ArrayF]: ...
    def beyond_range(self, alpha_deg: float) -> bool: ...
    @property
    def alpha_deg(self) -> ArrayF: ...
    @property
    def cd(self) -> ArrayF: ...
    @property
    def cl(self) -> ArrayF: ...
    @property
    def cm(self) -> ArrayF: ...
    @property
    def dcd_dlnre(self) -> ArrayF: ...
    @property
    def dcl_dlnre(self) -> ArrayF: ...
    @property
    def dcm_dlnre(self) -> ArrayF: ...
    @property
    def re_ref(self) -> float: ...
    @property
    def has_reynolds(self) -> bool: ...
    @property
    def alpha_edge_deg(self) -> float: ...
    @property
    def cl0_offset(self) -> float: ...
    @property
    def cm0_offset(self) -> float: ...

class Javelin:
    length_m: float
    mass_kg: float
    diameter_m: float
    area_m2: float
    com_from_tip_m: float
    inertia_kgm2: float
    def __init__(self, length_m: float = 0.696, mass_kg: float = 0.307, diameter_m: float = 0.0372,
                 area_m2: float = 1.09e-3, com_from_tip_m: float = 0.376,
                 inertia_kgm2: float = 1.34e-2) -> None: ...
    @staticmethod
    def from_json(path: PathArg) -> Javelin: ...
    @staticmethod
    def default() -> Javelin: ...

AeroArg = Union[None, AeroTable, str, PathLike]
JavelinArg = Union[None, Javelin, str, PathLike]
Effects = Optional[dict]

def air(temperature_C: float = 20.0, pressure_Pa: float = 101325.0) -> dict:
    """{temperature_C, pressure_Pa, rho_kgm3 [kg/m^3], mu_Pas [Pa s]}."""
def reynolds(speed_mps: float, temperature_C: float = 20.0, pressure_Pa: float = 101325.0,
             length_m: float = 0.696) -> float: ...
def effect_names() -> list: ...
def default_data_dir() -> str: ...

class SimResult:
    columns: list
    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def distance_m(self) -> float: ...
    @property
    def flight_time_s(self) -> float: ...
    @property
    def apex_m(self) -> float: ...
    @property
    def alpha_min_deg(self) -> float: ...
    @property
    def alpha_max_deg(self) -> float: ...
    @property
    def phidot_min_rad_s(self) -> float: ...
    @property
    def phidot_max_rad_s(self) -> float: ...
    @property
    def time_beyond_table_s(self) -> float: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def n_rhs(self) -> int: ...
    @property
    def t_s(self) -> ArrayF: ...
    @property
    def x_m(self) -> ArrayF: ...
    @property
    def y_m(self) -> ArrayF: ...
    @property
    def vx_mps(self) -> ArrayF: ...
    @property
    def vy_mps(self) -> ArrayF: ...
    @property
    def phi_deg(self) -> ArrayF: ...
    @property
    def phidot_rad_s(self) -> ArrayF: ...
    @property
    def alpha_deg(self) -> ArrayF: ...
    @property
    def samples(self) -> ArrayF:
        """(N, 8) array, columns as `columns`."""
    def summary(self) -> dict:
        """The keys and values of `jav_sim simulate --json`."""
    def brief_report(self) -> str: ...

def simulate(V0: float, theta0_deg: float, alpha0_deg: float, phidot0: float, y0: float,
             k: float = 0.9, aero: AeroArg = None, rate_hz: Optional[float] = None, *,
             sample_times_s: Optional[Sequence[float]] = None, javelin: JavelinArg = None,
             temperature_C: float = 20.0, pressure_Pa: float = 101325.0, effects: Effects = None,
             rtol: float = 1e-9, atol: float = 1e-9, method: str = "adams", ground: str = "com",
             t_max_s: float = 60.0, max_steps: int = 200000,
             continue_past_ground: bool = False) -> SimResult:
    """One flight [SI; angles in degrees, rates in rad/s]; defaults are jav_sim simulate's."""

def simulate_batch(releases: npt.ArrayLike, k: float = 0.9, aero: AeroArg = None, threads: int = 0, *,
                   javelin: JavelinArg = None, temperature_C: float = 20.0,
                   pressure_Pa: float = 101325.0, effects: Effects = None, rtol: float = 1e-9,
                   atol: float = 1e-9, method: str = "adams", ground: str = "com",
                   t_max_s: float = 60.0, max_steps: int = 200000) -> ArrayF:
    """(N,) landing distances [m] of (N, 5) rows (V0, theta0_deg, alpha0_deg, phidot0, y0)."""

def __getattr__(name: str) -> Any: ...
