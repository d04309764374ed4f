"""Type stub of turbojav_core (pybind11). SI units; angles in degrees at the interface."""
from os import PathLike
from typing import Any, List, Optional, Sequence, Tuple, Union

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

class Air:
    """Air state; also readable as the dict air() returned before (a["rho_kgm3"], to_dict())."""
    temperature_C: float  # [C]
    pressure_Pa: float  # [Pa]
    rho_kgm3: float  # [kg/m^3]
    mu_Pas: float  # [Pa s]
    def to_dict(self) -> dict: ...
    def __getitem__(self, key: str) -> float: ...

def air(temperature_C: float = 20.0, pressure_Pa: float = 101325.0) -> Air:
    """Air with rho_kgm3 [kg/m^3] (ideal gas) and mu_Pas [Pa s] (Sutherland)."""
def reynolds(speed_mps: float, temperature_C: float = 20.0, pressure_Pa: float = 101325.0,
             length_m: float = 0.696) -> float: ...
def effect_names() -> list: ...
def default_data_dir() -> str: ...
def data_dir() -> str:
    """The data folder: set_data_dir(), $TURBOJAV_DATA_DIR, an installed tree, the source tree."""
def set_data_dir(folder: str) -> None:
    """Use folder as the data folder from now on; "" clears the choice."""
def data_dir_candidates() -> list:
    """[{source, path, usable}] of data_dir()'s search, in order."""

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
    def to_dict(self) -> dict:
        """Equal to `jav_sim simulate --json`."""
    def summary(self) -> dict:
        """The same as to_dict()."""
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

class _DictView:
    """A result readable as the dict of its to_dict(): r["key"], "key" in r, keys(), r == dict."""
    def to_dict(self) -> dict: ...
    def __getitem__(self, key: str) -> Any: ...
    def __contains__(self, key: object) -> bool: ...
    def keys(self) -> Any: ...
    def get(self, key: str, default: Any = None) -> Any: ...
    def __len__(self) -> int: ...

class AeroReduction(_DictView):
    """The wind-tunnel reduction; to_dict() equals `jav_sim aero --json`."""
    status: str
    message: str
    re_min: float
    re_max: float
    re_ref: float
    dof: float
    noise_scale: float
    slopes_in_table: bool
    slope_rule: str
    warnings: list
    checks: dict
    aero_table: AeroTable
    def brief_report(self) -> str: ...
    def table(self) -> dict:
        """Per-alpha columns {name: float64 array}."""
    def to_dataframe(self) -> Any:
        """table() as a pandas.DataFrame (pandas optional)."""

def reduce_wind_tunnel(wind_tunnel_csv: PathArg, javelin: JavelinArg = None, confidence: float = 0.95,
                       run_offsets: bool = True, keep_insignificant_slopes: bool = False) -> AeroReduction:
    """Per-alpha Cd, Cl, Cm [-], Re slopes, run offsets; to_dict() = `jav_sim aero --json`."""
def aero_table_from_wind_tunnel(wind_tunnel_csv: PathArg, javelin: JavelinArg = None,
                                confidence: float = 0.95, run_offsets: bool = True,
                                keep_insignificant_slopes: bool = False) -> AeroTable: ...
def fig2_data(wind_tunnel_csv: PathArg, javelin: JavelinArg = None,
              re_alphas_deg: Optional[Sequence[float]] = None, spline_step_deg: float = 0.5,
              confidence: float = 0.95, run_offsets: bool = True,
              keep_insignificant_slopes: bool = False) -> dict:
    """{csv name: {column: float64 array}} as `jav_sim aero --reduced DIR` writes."""

TrackArg = Union[str, PathLike, dict]

class ReleaseEstimate(_DictView):
    """Release conditions at t = 0 with one-sigma uncertainties; to_dict() = `jav_sim release --json`."""
    status: str
    message: str
    method: str
    terms: str
    V0_mps: float
    theta0_deg: float
    phi0_deg: float
    alpha0_deg: float
    phidot0_rad_s: float
    y0_m: float
    V0_mps_std: float
    theta0_deg_std: float
    phi0_deg_std: float
    alpha0_deg_std: float
    phidot0_rad_s_std: float
    y0_m_std: float
    covariance: ArrayF
    n_samples: int
    n_outliers: int
    rms_pos_m: float
    rms_phi_deg: float
    sigma_pos_m: float
    sigma_phi_deg: float
    noise_estimated: bool
    chi2_reduced: float
    iterations: int
    def brief_report(self) -> str: ...

def estimate_release(track: TrackArg, method: str = "engine", sigma_pos_m: Optional[float] = None,
                     sigma_phi_deg: Optional[float] = None, corrections: bool = True,
                     x_offset: bool = True, aero: AeroArg = None, javelin: JavelinArg = None,
                     temperature_C: Optional[float] = None, pressure_Pa: Optional[float] = None,
                     skip_bad: bool = False) -> Union[ReleaseEstimate, "CampaignReleases"]:
    """A ReleaseEstimate for a track (to_dict() = `jav_sim release --json`); for a campaign folder
    a CampaignReleases (to_dict() = `jav_sim release DIR --json`)."""

class CampaignReleases(_DictView):
    """Every throw's release estimate; to_dict() = `jav_sim release DIR --json`."""
    status: str  # 'ok' or 'partial' (skip_bad skipped throws)
    message: str
    campaign: str
    aero_source: str
    warnings: list
    throw_id: np.ndarray  # int
    estimates: List[ReleaseEstimate]
    def brief_report(self) -> str: ...
    def table(self) -> dict:
        """{throw_id, V0_mps, V0_mps_std, ..., y0_m_std, chi2_reduced, rms_pos_m, rms_phi_deg: arrays; terms: list}."""
    def to_dataframe(self) -> Any: ...

class OptimizeResult(_DictView):
    """The optimal release; to_dict() = `jav_sim optimize --json`."""
    status: str  # 'ok' or 'starts_disagree'
    message: str
    model: str
    V0_mps: float
    y0_m: float
    theta0_deg: float
    alpha0_deg: float
    phidot0_rad_s: float
    distance_m: float
    flight_time_s: float
    apex_m: float
    fixed: dict
    at_bound: dict
    curvature: dict
    starts_agree: bool
    spread_distance_m: float
    n_evals: int
    def brief_report(self) -> str: ...
    def starts(self) -> dict:
        """{method: list, theta0_deg, alpha0_deg, phidot0_rad_s, distance_m, n_evals: arrays}."""
    def to_dataframe(self) -> Any: ...

class DistanceMap:
    """Distances on theta0 x alpha0 x phidot0; readable as its dict (no ==)."""
    status: str
    message: str
    model: str
    V0_mps: float
    y0_m: float
    theta0_deg: ArrayF
    alpha0_deg: ArrayF
    phidot0_rad_s: ArrayF
    distance_m: ArrayF  # (nT, nA, nP) [m]
    n_threads: int
    def to_dict(self) -> dict: ...
    def __getitem__(self, key: str) -> Any: ...
    def keys(self) -> Any: ...
    def brief_report(self) -> str: ...
    def table(self) -> dict:
        """{theta0_deg, alpha0_deg, phidot0_rad_s, distance_m}: the rows of `jav_sim map`."""
    def to_dataframe(self) -> Any: ...

def optimize(V0: float = 16.0, y0: float = 2.0, k: Optional[float] = None, aero: AeroArg = None, *,
             model: Optional[PathArg] = None, effects: Effects = None, javelin: JavelinArg = None,
             temperature_C: float = 20.0, pressure_Pa: float = 101325.0,
             theta0_min_deg: float = 10.0, theta0_max_deg: float = 70.0,
             alpha0_min_deg: float = -20.0, alpha0_max_deg: float = 20.0,
             phidot0_min_rad_s: float = -10.0, phidot0_max_rad_s: float = 10.0,
             theta0_deg: Optional[float] = None, alpha0_deg: Optional[float] = None,
             phidot0_rad_s: Optional[float] = None, global_algorithm: str = "direct-l",
             local_algorithm: str = "bobyqa", global_evals: int = 600, local_evals: int = 400,
             starts: int = 3, seed: int = 1, agree_tol_m: float = 0.01, method: str = "dopri5",
             rtol: float = 1e-9, robust: Optional[str] = None, sd_V0_mps: float = 0.5,
             sd_theta0_deg: float = 2.0, sd_alpha0_deg: float = 3.0, sd_phidot0_rad_s: float = 1.0,
             sd_y0_m: float = 0.05, cov: Union[npt.ArrayLike, PathArg, None] = None,
             scatter_from: Optional[PathArg] = None, wind_mps: float = 0.0, wind_sd_mps: float = 0.0,
             robust_samples: int = 256, check_samples: int = 4096, robust_seed: int = 1,
             threads: int = 2) -> Union[OptimizeResult, "RobustResult"]:
    """An OptimizeResult (to_dict() = `jav_sim optimize --json`): optimal theta0_deg, alpha0_deg,
    phidot0_rad_s, distance_m. With robust='mean'|'p10'|'p50': a RobustResult (to_dict() =
    `--robust STAT --json`)."""

# --- release scatter (dispersion.hpp) ---
class DispersionResult(_DictView):
    """`jav_sim dispersion`: to_dict() is its JSON; the samples are numpy arrays."""
    status: str
    message: str
    model: str
    n_samples: int
    seed: int
    fraction_beyond_alpha_range: float
    aim: dict
    scatter: dict
    distance: dict                # {mean, std, p05, p10, p50, p90, p95} [m]
    marks_m: ArrayF
    mark_probability: ArrayF
    sobol: Optional[dict]
    distance_m: ArrayF            # (N,) [m]
    time_beyond_table_s: ArrayF   # (N,) [s]
    inputs: ArrayF                # (N, 6) V0 [m/s], theta0 [deg], alpha0 [deg], phidot0 [rad/s], y0 [m], wind [m/s]
    input_names: List[str]
    active_inputs: List[str]      # columns of f_AB
    f_B: ArrayF                   # (N,) [m]
    f_AB: ArrayF                  # (N, d) [m]
    n_flights: int
    def brief_report(self) -> str: ...
    def samples(self) -> dict:
        """The CSV columns of `jav_sim dispersion --out` as arrays."""
    def to_dataframe(self) -> Any: ...

class RobustResult(_DictView):
    """`jav_sim optimize --robust STAT`: to_dict() is its JSON."""
    status: str  # 'ok' or 'check_failed'
    message: str
    model: str
    stat: str
    V0_mps: float
    y0_m: float
    theta0_deg: float
    alpha0_deg: float
    phidot0_rad_s: float
    stat_distance_m: float
    nominal: OptimizeResult
    nominal_stat_distance_m: float
    gain_m: float
    searched: List[float]
    searched_stat_distance_m: float
    searched_gain_m: float
    searched_gain_se_m: float
    significant: bool
    move: List[float]
    why: List[str]
    n_samples: int
    n_check: int
    seed: int
    check_seed: int
    check_stat_distance_m: float
    check_nominal_stat_distance_m: float
    check_searched_stat_distance_m: float
    check_holds: bool
    n_evals: int
    n_flights: int
    def brief_report(self) -> str: ...

RobustOptimizeResult = RobustResult

class CampaignScatter:
    """An athlete's release scatter; readable as its dict (no ==)."""
    median: dict
    sd: dict
    covariance: ArrayF  # (5, 5)
    sample_covariance: ArrayF
    estimation_covariance: ArrayF
    n_throws: int
    notes: list
    def to_dict(self) -> dict: ...
    def __getitem__(self, key: str) -> Any: ...

def dispersion(V0: float = 16.0, theta0_deg: float = 42.45, alpha0_deg: float = -0.48,
               phidot0_rad_s: float = -0.458, y0: float = 2.0, *, k: Optional[float] = None,
               aero: AeroArg = None, model: Optional[PathArg] = None, effects: Effects = None,
               javelin: JavelinArg = None, temperature_C: float = 20.0, pressure_Pa: float = 101325.0,
               sd_V0_mps: float = 0.5, sd_theta0_deg: float = 2.0, sd_alpha0_deg: float = 3.0,
               sd_phidot0_rad_s: float = 1.0, sd_y0_m: float = 0.05,
               cov: Union[npt.ArrayLike, PathArg, None] = None, scatter_from: Optional[PathArg] = None,
               wind_mps: float = 0.0, wind_sd_mps: float = 0.0, samples: int = 4096, seed: int = 1,
               marks_m: Sequence[float] = (), bootstrap: int = 100, conf_level: float = 0.95,
               sobol: bool = True, threads: int = 2, method: str = "dopri5", rtol: float = 1e-9,
               aim_from_campaign: bool = True) -> DispersionResult:
    """Distance distribution, marks and Sobol indices of a scattered release (`jav_sim dispersion`)."""

def campaign_scatter(campaign: PathArg) -> CampaignScatter:
    """{median, sd, covariance (5, 5), sample_covariance, estimation_covariance, n_throws, notes}."""

def distance_map(V0: float = 16.0, y0: float = 2.0, theta0_deg: Sequence[float] = (30.0, 40.0, 50.0),
                 k: Optional[float] = None, aero: AeroArg = None, *, model: Optional[PathArg] = None,
                 effects: Effects = None, javelin: JavelinArg = None, temperature_C: float = 20.0,
                 pressure_Pa: float = 101325.0, grid: int = 81, alpha0_min_deg: float = -20.0,
                 alpha0_max_deg: float = 20.0, phidot0_min_rad_s: float = -10.0,
                 phidot0_max_rad_s: float = 10.0, threads: int = 2, method: str = "dopri5",
                 rtol: float = 1e-9) -> DistanceMap:
    """DistanceMap: V0_mps, y0_m, theta0_deg, alpha0_deg, phidot0_rad_s, distance_m (nT, nA, nP), n_threads, model."""

class TrackNoise:
    pos_m: float  # [m]
    phi_rad: float  # [rad]
    phi_deg: float  # [deg]

class Metrics:
    """Pooled errors over the throws; to_dict() is the JSON's 'baseline' / 'final' object."""
    median_abs_distance_error_pct: float
    max_abs_distance_error_pct: float
    within_5pct_fraction: float
    median_distance_bias_pct: float
    trajectory_rmse_m: float
    phi_rmse_deg: float
    apex_error_m: float
    def to_dict(self) -> dict: ...

class ThrowErrors:
    id: int
    distance_sim_m: float
    distance_tape_m: float
    distance_track_m: float
    distance_error_pct: float
    apex_sim_m: float
    apex_meas_m: float
    rmse_pos_m: float
    rmse_phi_rad: float
    rmse_alpha_rad: float
    alpha_amp_ratio: float

class FitCampaignResult(_DictView):
    """The finding of fit(); to_dict() == `jav_sim fit --json`."""
    status: str  # 'converged' or 'not_converged'
    message: str
    effect: str
    param_name: str  # e.g. 'k'
    full_param_name: str  # e.g. 'pitch_damping_quadratic.k'
    param: float
    param_std: float
    noise: TrackNoise
    rms_normalised: float
    baseline: Metrics
    final_metrics: Metrics
    baseline_throws: list[ThrowErrors]
    final_throws: list[ThrowErrors]
    throw_id: np.ndarray  # int, campaign order
    tape_m: np.ndarray
    baseline_distance_m: np.ndarray
    final_distance_m: np.ndarray
    baseline_error_pct: np.ndarray
    final_error_pct: np.ndarray
    fig3_throw_id: int  # 0: no Fig. 3 asked for
    fig3_k_simulation_B: float
    fig3_series: dict  # {'measured', 'simulation_A', 'simulation_B'} -> {column: np.ndarray}
    def brief_report(self) -> str: ...
    def table(self) -> dict:
        """The JSON's throws rows as {column: np.ndarray} (18 columns, throw_id first)."""
    def to_dataframe(self) -> Any: ...

def fit(campaign_dir: PathArg, effect: str = "pitch_damping_quadratic", throw_id: Optional[int] = None,
        fig3_k: Optional[float] = None, *, javelin: Optional[PathArg] = None,
        tape_sigma_m: float = 0.05, threads: int = 0, verbose: bool = False) -> FitCampaignResult:
    """Least-squares fit over a campaign: a FitCampaignResult (to_dict() == `jav_sim fit --json`)."""

fit_campaign = fit  # the older name of the same function

class DataCheck:
    name: str
    value: float
    expected: float
    tolerance: float
    verdict: str  # 'ok', 'suspect', 'fail'
    basis: str
    points_to: list[str]

class SelectedTerm:
    name: str
    kind: str  # 'physics' or 'instrument'
    candidate: int  # index in AnalysisResult.candidates
    param_names: list[str]
    params: list[float]
    params_std: list[float]

class CandidateResult:
    effects: list[str]
    effect: str  # joined by '+'
    kind: str
    param_names: list[str]
    params: list[float]
    params_std: list[float]
    bic: float
    rms_normalised: float
    delta_bic: float
    rms_reduction: float  # fraction (the JSON: rms_reduction_pct)
    distance_shift_m: float
    cv_rmse_m: Optional[float]  # None: not computed
    cv_tape_rmse_m: Optional[float]
    jackknife_std: list[float]
    plausible: bool
    accepted: bool
    reason: str

class ModelFitSummary:
    rms_normalised: float
    bic: float
    cv_rmse_m: float
    cv_tape_rmse_m: float
    chi2: float
    n_residuals: int

class EvidenceScore:
    effect: str
    r_moment: float
    r_force: float
    r_total: float
    implied: float

class PitchSignature:
    amp_ratio: float
    decay_meas_1_s: float
    decay_sim_1_s: float
    phase_drift_s: float
    along_track_residual_accel_mps2: float

class FieldInstrument:
    time_scale: float
    pos_scale: float
    time_offset_s: float
    def neutral(self) -> bool: ...

class AnalysisContext:
    campaign_dir: str
    n_throws: int
    javelin_source: str
    warnings: list[str]
    reynolds_dependence: bool
    noise: TrackNoise
    javelin_length_m: float
    field_rate_hz: float
    release_rate_hz: float
    static_margin_over_length: float

class AnalysisResult(_DictView):
    """The finding of analyze(); to_dict() == `jav_sim analyze --json`."""
    status: str  # 'nothing_missing', 'explained', 'unexplained'
    message: str
    explanation: str
    data_checks: list[DataCheck]
    data_checks_corrected: list[DataCheck]
    instrument_correction: FieldInstrument
    release_camera_suspect: bool
    candidates: list[CandidateResult]  # order tried (the JSON sorts by BIC)
    selected_terms: list[SelectedTerm]
    selected: list[str]
    selected_params: list[float]
    baseline: Metrics
    final_metrics: Metrics
    baseline_uncorrected: Metrics
    baseline_throws: list[ThrowErrors]
    final_throws: list[ThrowErrors]
    throw_id: np.ndarray
    nominal_fit: ModelFitSummary
    final_fit: ModelFitSummary
    nominal_rms_normalised: float
    final_rms_normalised: float
    context: AnalysisContext
    evidence: list[EvidenceScore]
    signatures: PitchSignature
    tape_conflict_candidate: int
    discrepancy_wins: bool
    overlay_throw_id: int
    overlay_series: dict  # {'measured', 'nominal', 'final'} -> {column: np.ndarray}
    def brief_report(self) -> str: ...
    def table(self, name: str = "throws") -> dict:
        """'throws' (the JSON's rows), 'candidates' (order tried) or 'residuals' (residuals_nominal.csv)."""
    def to_dataframe(self, name: str = "throws") -> Any: ...

def analyze(campaign_dir: PathArg, *, candidates: Optional[Sequence[str]] = None, max_effects: int = 3,
            bic_threshold: float = 10.0, min_rms_reduction: float = 0.02,
            min_distance_shift_m: float = 0.05, cv_folds: int = 5, javelin: Optional[PathArg] = None,
            threads: int = 0, verbose: bool = False, report_dir: Optional[PathArg] = None) -> AnalysisResult:
    """Blind closed loop: an AnalysisResult (to_dict() == `jav_sim analyze --json`; the CLI's defaults)."""

analyze_campaign = analyze  # the older name of the same function

class TrackResult(_DictView):
    """track_video()'s result; to_dict() is the dict it returned before (no ==: numpy values)."""
    status: str  # 'ok', 'partial', 'not_found'
    message: str
    warnings: list[str]
    n_frames: int
    n_found: int
    container_fps: float
    width_px: int
    height_px: int
    noise_sigma: float
    calibration: dict
    frame: np.ndarray  # int64
    found: np.ndarray  # bool
    partial: np.ndarray
    inconsistent: np.ndarray
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    phi_deg: np.ndarray
    u_px: np.ndarray
    v_px: np.ndarray
    tip_u_px: np.ndarray
    tip_v_px: np.ndarray
    length_m: np.ndarray
    quality: np.ndarray
    sigma_along_m: np.ndarray
    sigma_cross_m: np.ndarray
    sigma_phi_deg: np.ndarray
    def csv(self) -> str: ...
    def brief_report(self) -> str: ...
    def table(self) -> dict: ...
    def to_dataframe(self) -> Any: ...

def track_video(video: PathArg, calib: Optional[PathArg] = None, *, javelin: JavelinArg = None,
                threshold_sigma: float = 5.0, end_fraction: float = 0.3, background_samples: int = 41,
                max_speed_mps: float = 60.0, min_length_fraction: float = 0.45,
                max_length_fraction: float = 2.5, overlay_path: Optional[PathArg] = None) -> TrackResult:
    """Per-frame CoM x_m, y_m [m], phi_deg [deg], pixels and quality of the javelin in a video
    (only when built with the OpenCV tracker)."""

def read_calibration(path: PathArg) -> dict:
    """Camera calibration: fps, t0_s [s], image size [px], homography (3, 3)."""
