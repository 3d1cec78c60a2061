"""A sea state as deck motion: the spec and its frequency components (issue 16).

Not in the thesis (Sec. 5.2: "more complex and realistic models of these
motions"). The deck's five joints (surge x, sway y, heave z, pitch, roll; the
chain of ``model/ship_frames.py``) each move as a sum of sinusoids::

    q_j(t) = sum_k A_jk sin(w_jk t + phi_jk)

:class:`DeckComponents` holds (A, w, phi) for every joint; today's sinusoids
(Tables 4.6-4.7) are the case of one component per joint, and
:func:`sea_state_components` builds N per joint from a :class:`SeaStateSpec`,
from either source (spectra and their discretisation: ``model/sea_spectra.py``):

(a) ``source: motion_spectra``: a JONSWAP-shaped spectrum per DOF with a
    significant amplitude (2 sqrt(m0)) and a peak period; defaults Tables
    4.6-4.7's amplitudes as significant values and their periods as peak
    periods. Translations, as in Table 4.7, are the field term of Eq. 4.1 in
    g (the base's acceleration is minus it); each acceleration component a_k
    (g) moves the joint by a_k g / w_k^2. Each DOF draws its own phases (the
    thesis gives no cross-spectra: the DOFs are independent).
(b) ``source: wave_spectrum``: a JONSWAP wave spectrum (Hs, Tp, gamma; or a
    WMO sea-state code) travelling at ``heading_deg``, times the RAO table of
    ``rao_file``: one set of wave phases, each DOF's component phase is the
    wave's plus its RAO phase (the DOFs are coherent, as on a real ship).

Phases are uniform from ``seed``; with ``random_phases: false`` every
component starts at the DOF's phase (a): the thesis's Eq. 4.2 zeros; (b): the
RAO's phase), so a one-component spectrum (``components: 1``, the spectral
line) is a sinusoid of amplitude sqrt(2 m0) = A_s / sqrt(2) at the peak
period: with A_s = sqrt(2) x Table 4.6-4.7's amplitudes it is the thesis's
motion (tests/test_sea_state.py checks 1e-9).
"""

import dataclasses
import functools
import math
from dataclasses import field
from pathlib import Path
from typing import Optional

import numpy as np

from shipcrane_drake.errors import ShipMotionError
from shipcrane_drake.model import sea_spectra
from shipcrane_drake.model.parameters import physical_constants, ship_motion_parameters

SOURCES = ("motion_spectra", "wave_spectrum")
MAX_COMPONENTS = 5000
MAX_SIGNIFICANT_HEIGHT_M = 30.0  # beyond any recorded sea (the largest measured Hs are ~20 m)
MIN_PEAK_PERIOD_S = 2.0  # as the sinusoids' MIN_SHIP_PERIOD_S (checks/config_checks.py)
MAX_PEAK_PERIOD_S = 40.0  # swell beyond ~25 s is rare; a deck does not follow longer waves
# (a): the tilt bound of model/ship_frames.py applies to a significant amplitude
# times ~2 (the largest of ~1000 Rayleigh peaks is ~1.86 A_s).
MAX_SIGNIFICANT_TILT_DEG = 25.0
MAX_SIGNIFICANT_ACCELERATION_G = 0.5


def _thesis(name):
    return field(default_factory=lambda: float(getattr(ship_motion_parameters(), name)))


@dataclasses.dataclass
class MotionSpectra:
    """Source (a): per-DOF JONSWAP-shaped spectra; defaults Tables 4.6-4.7.

    ``*_significant_amplitude_*``: 2 sqrt(m0) of the DOF (deg for the
    rotations; g of Eq. 4.1's field term for the translations); zero = off.
    ``*_peak_period_s``: the spectrum's peak period (> 0 when the DOF is on).
    ``*_phase_deg``: added to every component's phase (Eq. 4.2's zeros).
    """

    pitch_significant_amplitude_deg: float = _thesis("pitch_amplitude_deg")
    pitch_peak_period_s: float = _thesis("pitch_period_s")
    roll_significant_amplitude_deg: float = _thesis("roll_amplitude_deg")
    roll_peak_period_s: float = _thesis("roll_period_s")
    surge_significant_amplitude_g: float = _thesis("longitudinal_amplitude_g")
    surge_peak_period_s: float = _thesis("acceleration_period_s")
    sway_significant_amplitude_g: float = _thesis("transverse_amplitude_g")
    sway_peak_period_s: float = _thesis("acceleration_period_s")
    heave_significant_amplitude_g: float = _thesis("vertical_amplitude_g")
    heave_peak_period_s: float = _thesis("acceleration_period_s")
    pitch_phase_deg: float = 0.0
    roll_phase_deg: float = 0.0
    surge_phase_deg: float = 0.0
    sway_phase_deg: float = 0.0
    heave_phase_deg: float = 0.0

    def amplitude_field(self, dof: str) -> str:
        unit = "deg" if dof in ("pitch", "roll") else "g"
        return f"{dof}_significant_amplitude_{unit}"


@dataclasses.dataclass
class WaveSpectrum:
    """Source (b): a JONSWAP wave spectrum and the vessel's RAOs.

    ``sea_state_code``: a WMO code 0-9 (``sea_spectra.WMO_SEA_STATES``) whose
    Hs and typical Tp stand in for ``significant_height_m`` /
    ``peak_period_s`` when those are not given (None); ``gamma`` None is DNV's
    gamma from Tp / sqrt(Hs). ``heading_deg`` in [0, 360): the direction the
    waves travel, from the bow towards port (180: head seas). ``rao_file``:
    a bundled name (data/rao/) or a CSV path (relative: to the scenario's
    folder, else the working directory).
    """

    sea_state_code: Optional[int] = None
    significant_height_m: Optional[float] = None
    peak_period_s: Optional[float] = None
    gamma: Optional[float] = 3.3
    heading_deg: float = 150.0
    rao_file: str = sea_spectra.GENERIC_RAO_FILE

    def hs_tp(self) -> tuple:
        code = sea_spectra.WMO_SEA_STATES.get(self.sea_state_code)
        hs = self.significant_height_m if self.significant_height_m is not None else (code.hs_m if code else None)
        tp = self.peak_period_s if self.peak_period_s is not None else (code.tp_s if code else None)
        return hs, tp

    def peak_factor(self) -> float:
        if self.gamma is not None:
            return self.gamma
        hs, tp = self.hs_tp()
        return sea_spectra.dnv_peak_factor(hs, tp)


@dataclasses.dataclass
class SeaStateSpec:
    """An irregular sea for the deck (issue 16); see the module docstring.

    Attributes:
        source: "motion_spectra" (a, ``motion_spectra``) or "wave_spectrum"
            (b, ``wave``).
        seed: of the random phases.
        components: N frequency components per DOF (1: the spectral line).
        random_phases: False: every component at the DOF's own phase.
        gamma: peak factor of (a)'s JONSWAP shapes, in [1, 7].
    """

    source: str = "motion_spectra"
    seed: int = 0
    components: int = 200
    random_phases: bool = True
    gamma: float = 3.3
    motion_spectra: MotionSpectra = field(default_factory=MotionSpectra)
    wave: WaveSpectrum = field(default_factory=WaveSpectrum)

    # ---- checks ----------------------------------------------------------
    def problems(self, prefix: str = "sea_state") -> list:
        """Every problem of the values, each naming its field and the allowed range."""
        out = []
        if self.source not in SOURCES:
            out.append(f"{prefix}.source: {self.source!r} is not one of {list(SOURCES)}")
        if not 1 <= self.components <= MAX_COMPONENTS:
            out.append(f"{prefix}.components: {self.components} must be in 1-{MAX_COMPONENTS}")
        if self.seed < 0:
            out.append(f"{prefix}.seed: {self.seed} must be >= 0")
        if self.source == "motion_spectra":
            if not sea_spectra.MIN_GAMMA <= self.gamma <= sea_spectra.MAX_GAMMA:
                out.append(f"{prefix}.gamma: {self.gamma} must be in [1, 7] (DNV-RP-C205 3.5.5.5)")
            out += _motion_spectra_problems(self.motion_spectra, f"{prefix}.motion_spectra")
        elif self.source == "wave_spectrum":
            out += _wave_problems(self.wave, f"{prefix}.wave")
        return out

    def validate(self, prefix: str = "sea_state") -> "SeaStateSpec":
        problems = self.problems(prefix)
        if problems:
            raise ShipMotionError(problems[0], problems)
        return self

    def is_zero(self) -> bool:
        return not np.any(sea_state_components(self).amplitude)


def _motion_spectra_problems(spectra: MotionSpectra, prefix: str) -> list:
    out = []
    for dof in sea_spectra.DOF_NAMES:
        amp_field = spectra.amplitude_field(dof)
        amp = getattr(spectra, amp_field)
        period = getattr(spectra, f"{dof}_peak_period_s")
        bound = MAX_SIGNIFICANT_TILT_DEG if amp_field.endswith("deg") else MAX_SIGNIFICANT_ACCELERATION_G
        unit = amp_field.rsplit("_", 1)[1]
        if not 0.0 <= amp <= bound:
            out.append(f"{prefix}.{amp_field}: {amp} must be in [0, {bound:g}] {unit}")
        if amp > 0 and not MIN_PEAK_PERIOD_S <= period <= MAX_PEAK_PERIOD_S:
            out.append(f"{prefix}.{dof}_peak_period_s: {period} must be in "
                       f"[{MIN_PEAK_PERIOD_S:g}, {MAX_PEAK_PERIOD_S:g}] s when {amp_field} is {amp}")
    return out


def _wave_problems(wave: WaveSpectrum, prefix: str) -> list:
    out = []
    if wave.sea_state_code is not None and wave.sea_state_code not in sea_spectra.WMO_SEA_STATES:
        out.append(f"{prefix}.sea_state_code: {wave.sea_state_code} must be an integer 0-9 (WMO code table 3700)")
        return out
    hs, tp = wave.hs_tp()
    if hs is None:
        out.append(f"{prefix}.significant_height_m: give it or sea_state_code")
    elif not 0.0 <= hs <= MAX_SIGNIFICANT_HEIGHT_M:
        out.append(f"{prefix}.significant_height_m: {hs} must be in [0, {MAX_SIGNIFICANT_HEIGHT_M:g}] m")
    if tp is None:
        out.append(f"{prefix}.peak_period_s: give it or sea_state_code")
    elif not MIN_PEAK_PERIOD_S <= tp <= MAX_PEAK_PERIOD_S:
        out.append(f"{prefix}.peak_period_s: {tp} must be in [{MIN_PEAK_PERIOD_S:g}, {MAX_PEAK_PERIOD_S:g}] s")
    if wave.gamma is not None and not sea_spectra.MIN_GAMMA <= wave.gamma <= sea_spectra.MAX_GAMMA:
        out.append(f"{prefix}.gamma: {wave.gamma} must be in [1, 7] (DNV-RP-C205 3.5.5.5), or null for DNV's")
    if not 0.0 <= wave.heading_deg < 360.0:
        out.append(f"{prefix}.heading_deg: {wave.heading_deg} must be in [0, 360) deg "
                   "(the waves' travel from the bow towards port; 180: head seas)")
    try:
        table = _rao_table(wave.rao_file)
    except sea_spectra.RaoFileError as error:
        return out + [f"{prefix}.rao_file: {p}" for p in error.problems]
    if 0.0 <= wave.heading_deg < 360.0 and not table.covers_heading(wave.heading_deg):
        out.append(f"{prefix}.heading_deg: {wave.heading_deg} is outside {table.source}'s headings "
                   f"{table.headings_deg[0]:g}-{table.headings_deg[-1]:g} deg")
    return out


def _rao_table(name: str) -> sea_spectra.RaoTable:
    path = sea_spectra.resolve_rao_path(name)
    mtime = path.stat().st_mtime_ns if path.is_file() else 0
    return _rao_table_cached(str(path), str(name), mtime)


@functools.lru_cache(maxsize=16)
def _rao_table_cached(path: str, name: str, mtime_ns: int) -> sea_spectra.RaoTable:
    return sea_spectra.read_rao_table(name if not Path(path).is_file() else path)


# --------------------------------------------------------------------------
# Components
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class DeckComponents:
    """q_j(t) = sum_k amplitude[j, k] sin(frequency[j, k] t + phase[j, k]), joints x y z pitch roll.

    Amplitudes m (translations) and rad (rotations), frequencies rad/s,
    phases rad; shape (5, N) each (zero amplitude: unused).
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray

    def evaluate(self, t, derivative: int = 0, chunk: int = 4096) -> np.ndarray:
        """The joints' positions (0), velocities (1) or accelerations (2), shape (5,) + shape(t)."""
        t = np.asarray(t, dtype=float)
        flat = t.reshape(-1)
        out = np.empty((self.amplitude.shape[0], flat.size))
        scale = self.amplitude * self.frequency**derivative
        shift = derivative * math.pi / 2.0  # d/dt sin(x) = sin(x + pi/2)
        for start in range(0, flat.size, chunk):
            tt = flat[start:start + chunk]
            arg = self.frequency[:, :, None] * tt[None, None, :] + (self.phase + shift)[:, :, None]
            out[:, start:start + chunk] = np.einsum("jk,jkt->jt", scale, np.sin(arg))
        return out.reshape((self.amplitude.shape[0],) + t.shape)

    def concatenated(self, other: "DeckComponents") -> "DeckComponents":
        return DeckComponents(*(np.concatenate([a, b], axis=1) for a, b in (
            (self.amplitude, other.amplitude), (self.frequency, other.frequency), (self.phase, other.phase))))


def _key(spec: SeaStateSpec) -> tuple:
    wave = spec.wave
    rao_path = sea_spectra.resolve_rao_path(wave.rao_file)
    mtime = rao_path.stat().st_mtime_ns if spec.source == "wave_spectrum" and rao_path.is_file() else 0
    return (dataclasses.astuple(spec), mtime)


_COMPONENTS: dict = {}  # _key(spec) -> DeckComponents


def sea_state_components(spec: SeaStateSpec) -> DeckComponents:
    """The deck joints' components of a (valid) sea state; cached per spec value and RAO file."""
    key = _key(spec)
    if key not in _COMPONENTS:
        if len(_COMPONENTS) >= 32:
            _COMPONENTS.clear()
        _COMPONENTS[key] = _components(spec)
    return _COMPONENTS[key]


def _components(spec: SeaStateSpec) -> DeckComponents:
    n = spec.components
    if spec.source == "wave_spectrum":
        return _wave_components(spec, n)
    g = physical_constants().gravity_m_s2
    shape = (len(sea_spectra.DOF_NAMES), n)
    amplitude, frequency = np.zeros(shape), np.zeros(shape)
    # one draw for all DOFs: DOF j's phases are row j
    phases = sea_spectra.random_phases(spec.seed, shape) if spec.random_phases else np.zeros(shape)
    spectra = spec.motion_spectra
    for j, dof in enumerate(sea_spectra.DOF_NAMES):
        amp = getattr(spectra, spectra.amplitude_field(dof))
        tp = getattr(spectra, f"{dof}_peak_period_s")
        phases[j] += math.radians(getattr(spectra, f"{dof}_phase_deg"))
        if amp == 0.0:
            continue
        w, dw = sea_spectra.frequency_grid(tp, n)
        a = sea_spectra.component_amplitudes(
            w, dw, functools.partial(sea_spectra.motion_spectrum, significant_amplitude_=amp, tp_s=tp,
                                     gamma=spec.gamma))
        frequency[j] = w
        if dof in ("pitch", "roll"):
            amplitude[j] = np.radians(a)
        else:  # field term in g: the joint moves a g / w^2 (model/ship_frames.py)
            amplitude[j] = a * g / (w * w)
    return DeckComponents(amplitude, frequency, phases)


def _wave_components(spec: SeaStateSpec, n: int) -> DeckComponents:
    wave = spec.wave
    hs, tp = wave.hs_tp()
    gamma = wave.peak_factor()
    w, dw = sea_spectra.frequency_grid(tp, n)
    zeta = sea_spectra.component_amplitudes(
        w, dw, lambda x: sea_spectra.jonswap(x, hs, tp, gamma))
    eps = sea_spectra.random_phases(spec.seed, n) if spec.random_phases else np.zeros(n)
    rao = _rao_table(wave.rao_file).at(w, wave.heading_deg)
    amplitude = np.abs(rao) * zeta[None, :]
    phase = eps[None, :] + np.angle(rao)
    frequency = np.broadcast_to(w, amplitude.shape).copy()
    return DeckComponents(amplitude, frequency, phase)


def wave_energy_outside_rao(spec: SeaStateSpec) -> float:
    """Fraction of the wave spectrum's m0 outside the RAO table's frequencies."""
    wave = spec.wave
    hs, tp = wave.hs_tp()
    if not hs:
        return 0.0
    table = _rao_table(wave.rao_file)
    wp = 2.0 * math.pi / tp
    fine = np.linspace(0.2 * wp, 40.0 * wp, 40001)
    s = sea_spectra.jonswap(fine, hs, tp, wave.peak_factor())
    inside = (fine >= table.frequencies_rad_s[0]) & (fine <= table.frequencies_rad_s[-1])
    total = sea_spectra.spectral_moment(fine, s)
    return 1.0 - sea_spectra.spectral_moment(fine, np.where(inside, s, 0.0)) / total


def target_spectrum(spec: SeaStateSpec, joint: int, w) -> np.ndarray:
    """The continuous spectrum the components of deck joint ``joint`` discretise.

    Of the joint's position: m^2 s/rad (translations), rad^2 s/rad (rotations).
    (a): the DOF's motion spectrum (translations: the field term's, in g,
    times (g / w^2)^2); (b): |RAO|^2 times the wave spectrum.
    """
    w = np.asarray(w, dtype=float)
    if spec.source == "motion_spectra":
        dof = sea_spectra.DOF_NAMES[joint]
        ms = spec.motion_spectra
        amp = getattr(ms, ms.amplitude_field(dof))
        if amp == 0.0:
            return np.zeros_like(w)
        s = sea_spectra.motion_spectrum(w, amp, getattr(ms, f"{dof}_peak_period_s"), spec.gamma)
        if dof in ("pitch", "roll"):
            return s * (math.pi / 180.0) ** 2
        g = physical_constants().gravity_m_s2
        return s * (g / np.maximum(w, 1e-9) ** 2) ** 2
    hs, tp = spec.wave.hs_tp()
    rao = _rao_table(spec.wave.rao_file).at(w, spec.wave.heading_deg)[joint]
    return np.abs(rao) ** 2 * sea_spectra.jonswap(w, hs, tp, spec.wave.peak_factor())
