"""Sea spectra, their discretisation, RAO tables and the WMO sea-state codes (issue 16).

The maths of an irregular sea, written once; ``model/sea_state.py`` turns a
scenario's sea state into the deck's motion components with it. Not in the
thesis (Sec. 5.2 names "more complex and realistic models of these motions"
as the next step); the conventions are DNV-RP-C205 (2010), Sec. 3.5.

Conventions
-----------
- Angular frequency ``w`` in rad/s; spectra are one-sided, per rad/s:
  ``S(w)`` in unit^2 s/rad, ``m_n = int_0^inf w^n S(w) dw``.
- Significant wave height ``Hs = 4 sqrt(m0)`` (DNV-RP-C205 3.5.3). The
  *significant amplitude* of a motion is half its significant double
  amplitude, ``A_s = 2 sqrt(m0)`` (= Hs / 2 for the wave itself). A sinusoid of
  amplitude A has m0 = A^2 / 2, so its significant amplitude is sqrt(2) A.
- JONSWAP (DNV-RP-C205 3.5.5.1)::

      S_J(w) = A_g S_PM(w) gamma^exp(-0.5 ((w - wp) / (sigma wp))^2)
      S_PM(w) = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (w / wp)^-4)
      A_g = 1 - 0.287 ln(gamma),  sigma = 0.07 (w <= wp), 0.09 (w > wp)

  ``wp = 2 pi / Tp``; gamma = 1 is Pierson-Moskowitz. A_g normalises m0 to
  Hs^2/16 to within ~1 % for gamma in [1, 7] (the range DNV gives);
  :func:`motion_spectrum` normalises exactly (numerically).
- Discretisation (:func:`frequency_grid`): N >= 2 components on an evenly
  spaced grid of cell midpoints over [GRID_LOW, GRID_HIGH] wp, amplitudes
  ``a_k = sqrt(2 S(w_k) dw)``, so ``sum a_k^2 / 2`` is the spectrum's energy
  in that range (> 99 % of m0 for a JONSWAP shape); the realisation repeats
  after 2 pi / dw. With N = 1 the spectrum collapses to its spectral line: one
  component at wp carrying the whole m0 (a = sqrt(2 m0)), i.e. a sinusoid.
  Phases are uniform in [0, 2 pi) from a seeded ``numpy.random.default_rng``
  (:func:`random_phases`).
- RAO tables (:func:`read_rao_table`): CSV, the layout of a hydrodynamic
  code's export (WAMIT, AQWA, OrcaFlex vessel types), one row per
  (frequency, heading); see ``RAO_COLUMNS``. The motion of a DOF for a wave
  component ``zeta sin(w t + eps)`` at the RAO origin (our base origin) is
  ``|H| zeta sin(w t + eps + phase)``: the phase is the motion's lead over
  the wave elevation, degrees. Frame: x forward, y port, z up (right-handed:
  positive roll lifts the port side, positive pitch lowers the bow), the deck
  frame of ``model/ship_frames.py``. Heading: the direction the waves travel,
  from the bow (+x) towards port (+y): 0 following seas, 90 beam seas
  travelling to port, 180 head seas. A table covering 0-180 deg serves 0-360
  by port-starboard symmetry (sway and roll change sign).
- WMO sea-state codes (WMO code table 3700): ``WMO_SEA_STATES``.
"""

import csv
import dataclasses
import functools
import math
from pathlib import Path
from typing import Optional

import numpy as np

from shipcrane_drake.model.parameters import DATA_DIR

RAO_DIR = DATA_DIR / "rao"
GENERIC_RAO_FILE = "generic-100m-vessel.csv"

# Frequency grid of the discretisation, multiples of the peak frequency: below
# 0.5 wp a JONSWAP shape holds exp(-1.25 * 16) ~ 2e-9 of its energy, above
# 4 wp ~0.5 % (the w^-5 tail).
GRID_LOW = 0.5
GRID_HIGH = 4.0
MIN_GAMMA, MAX_GAMMA = 1.0, 7.0  # DNV-RP-C205 3.5.5.5
DOF_NAMES = ("surge", "sway", "heave", "pitch", "roll")  # the deck's joint order


# --------------------------------------------------------------------------
# Spectra
# --------------------------------------------------------------------------
def pierson_moskowitz(w, hs_m: float, tp_s: float) -> np.ndarray:
    """S_PM(w), m^2 s/rad (DNV-RP-C205 Eq. 3.5.5.1)."""
    w = np.asarray(w, dtype=float)
    wp = 2.0 * math.pi / tp_s
    out = np.zeros_like(w)
    pos = w > 0
    wr = w[pos]
    out[pos] = 5.0 / 16.0 * hs_m**2 * wp**4 * wr**-5 * np.exp(-1.25 * (wr / wp) ** -4)
    return out


def jonswap(w, hs_m: float, tp_s: float, gamma: float = 3.3) -> np.ndarray:
    """S_J(w), m^2 s/rad (DNV-RP-C205 Eq. 3.5.5.3, A_g = 1 - 0.287 ln gamma)."""
    w = np.asarray(w, dtype=float)
    wp = 2.0 * math.pi / tp_s
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-0.5 * ((w - wp) / (sigma * wp)) ** 2)
    return (1.0 - 0.287 * math.log(gamma)) * pierson_moskowitz(w, hs_m, tp_s) * peak


def dnv_peak_factor(hs_m: float, tp_s: float) -> float:
    """DNV-RP-C205 3.5.5.5's gamma from Tp / sqrt(Hs) (5 below 3.6, 1 above 5)."""
    if hs_m <= 0:
        return 1.0
    r = tp_s / math.sqrt(hs_m)
    if r <= 3.6:
        return 5.0
    if r >= 5.0:
        return 1.0
    return math.exp(5.75 - 1.15 * r)


def spectral_moment(w, s, n: int = 0) -> float:
    """m_n = int w^n S(w) dw (trapezoid on the given samples)."""
    w = np.asarray(w, dtype=float)
    return float(np.trapezoid(w**n * np.asarray(s, dtype=float), w))


def significant_amplitude(m0: float) -> float:
    """A_s = 2 sqrt(m0): half the significant double amplitude 4 sqrt(m0)."""
    return 2.0 * math.sqrt(max(m0, 0.0))


@functools.lru_cache(maxsize=64)
def _unit_jonswap_m0(gamma: float) -> float:
    """m0 of jonswap(Hs = 1, Tp = 2 pi, gamma), by quadrature over [0.2, 40] wp (the rest: < 1e-8)."""
    w = np.linspace(0.2, 40.0, 80001)
    return spectral_moment(w, jonswap(w, 1.0, 2.0 * math.pi, gamma))


def motion_spectrum(w, significant_amplitude_: float, tp_s: float, gamma: float = 3.3) -> np.ndarray:
    """A JONSWAP-shaped motion spectrum with m0 = (A_s / 2)^2 exactly, unit^2 s/rad.

    The per-DOF spectra of a sea state given as motions (mode (a) of issue
    16): the JONSWAP shape of peak period ``tp_s`` and factor ``gamma``,
    scaled so that the significant amplitude 2 sqrt(m0) is ``significant_amplitude_``.
    """
    m0 = (significant_amplitude_ / 2.0) ** 2
    return jonswap(w, 1.0, tp_s, gamma) * (m0 / _unit_jonswap_m0(float(gamma)))


# --------------------------------------------------------------------------
# Discretisation
# --------------------------------------------------------------------------
def frequency_grid(tp_s: float, n: int):
    """(w, dw) of N components for peak period ``tp_s`` (module docstring).

    N >= 2: cell midpoints of [GRID_LOW, GRID_HIGH] wp, spacing dw (rad/s).
    N = 1: ``([wp], None)``: the spectral line at the peak.
    """
    wp = 2.0 * math.pi / tp_s
    if n == 1:
        return np.array([wp]), None
    dw = (GRID_HIGH - GRID_LOW) * wp / n
    return GRID_LOW * wp + (np.arange(n) + 0.5) * dw, dw


def component_amplitudes(w, dw: Optional[float], spectrum) -> np.ndarray:
    """a_k = sqrt(2 S(w_k) dw); with dw None (one line) the spectrum's whole m0: sqrt(2 m0).

    ``spectrum``: a function of w (array) giving S(w).
    """
    if dw is None:
        wp = float(w[0])
        fine = np.linspace(0.2 * wp, 40.0 * wp, 80001)
        return np.array([math.sqrt(2.0 * spectral_moment(fine, spectrum(fine)))])
    return np.sqrt(2.0 * spectrum(w) * dw)


def random_phases(seed: int, shape) -> np.ndarray:
    """Uniform phases in [0, 2 pi), rad, from ``numpy.random.default_rng(seed)``."""
    return np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, shape)


# --------------------------------------------------------------------------
# WMO sea-state codes (WMO code table 3700)
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SeaStateCode:
    """One WMO sea-state code.

    ``hs_low_m``-``hs_high_m``: the code's significant wave height range (WMO
    3700; code 9 is open-ended, ``hs_high_m`` = inf). ``hs_m``: the value
    used for the code, the middle of the range (14 m for code 9, its lower
    bound). ``tp_s``: a typical peak period, the most probable modal period of
    the open-ocean North Atlantic annual sea-state table of Bales (1983), as
    used in NATO STANAG 4194 (the WMO code gives no period; codes 0-1 take
    code 2's period, code 9 the ">8" row's): a representative value, not a law.
    """

    code: int
    description: str
    hs_low_m: float
    hs_high_m: float
    hs_m: float
    tp_s: float


WMO_SEA_STATES = {
    row[0]: SeaStateCode(*row)
    for row in (
        (0, "calm (glassy)", 0.0, 0.0, 0.0, 7.5),
        (1, "calm (rippled)", 0.0, 0.1, 0.05, 7.5),
        (2, "smooth (wavelets)", 0.1, 0.5, 0.3, 7.5),
        (3, "slight", 0.5, 1.25, 0.875, 7.5),
        (4, "moderate", 1.25, 2.5, 1.875, 8.8),
        (5, "rough", 2.5, 4.0, 3.25, 9.7),
        (6, "very rough", 4.0, 6.0, 5.0, 12.4),
        (7, "high", 6.0, 9.0, 7.5, 15.0),
        (8, "very high", 9.0, 14.0, 11.5, 16.4),
        (9, "phenomenal", 14.0, math.inf, 14.0, 20.0),
    )
}


def sea_state_code(code: int) -> SeaStateCode:
    if code not in WMO_SEA_STATES:
        raise ValueError(f"sea-state code {code!r}: must be an integer 0-9 (WMO code table 3700)")
    return WMO_SEA_STATES[code]


# --------------------------------------------------------------------------
# RAO tables
# --------------------------------------------------------------------------
# Required columns (any order; further columns, e.g. yaw, are ignored). Units:
# frequency rad/s, heading deg, translations m per m of wave amplitude,
# rotations deg per m, phases deg (lead over the wave elevation at the origin).
RAO_COLUMNS = (
    "frequency_rad_s", "heading_deg",
    "surge_amplitude_m_per_m", "surge_phase_deg",
    "sway_amplitude_m_per_m", "sway_phase_deg",
    "heave_amplitude_m_per_m", "heave_phase_deg",
    "pitch_amplitude_deg_per_m", "pitch_phase_deg",
    "roll_amplitude_deg_per_m", "roll_phase_deg",
)
RAO_UNITS = {"surge": "m_per_m", "sway": "m_per_m", "heave": "m_per_m", "pitch": "deg_per_m", "roll": "deg_per_m"}
_MIRRORED = ("sway", "roll")  # change sign between headings b and 360 - b


class RaoFileError(ValueError):
    """An RAO file that cannot be used; ``problems`` lists each (with its line)."""

    def __init__(self, problems: list):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


@dataclasses.dataclass
class RaoTable:
    """Complex RAOs on a (heading, frequency) grid.

    ``rao[d, i, j]``: DOF ``DOF_NAMES[d]`` at ``headings_deg[i]``,
    ``frequencies_rad_s[j]``; translations m/m, rotations rad/m (converted
    from the file's deg/m), complex amplitude |H| exp(i phase).
    """

    frequencies_rad_s: np.ndarray
    headings_deg: np.ndarray
    rao: np.ndarray
    source: str = ""

    def covers_heading(self, heading_deg: float) -> bool:
        h = _fold_heading(heading_deg, self.headings_deg)[0]
        return self.headings_deg[0] - 1e-9 <= h <= self.headings_deg[-1] + 1e-9

    def at(self, w, heading_deg: float) -> np.ndarray:
        """Complex RAOs (5, len(w)) at ``heading_deg``: linear in heading, then in frequency.

        Zero outside the tabulated frequencies (the file must cover the sea's
        spectrum; the sea state's checks say how much energy falls outside).
        """
        w = np.asarray(w, dtype=float)
        h, mirrored = _fold_heading(heading_deg, self.headings_deg)
        hs = self.headings_deg
        if len(hs) == 1:
            rows = self.rao[:, 0, :]
        else:
            i = int(np.clip(np.searchsorted(hs, h) - 1, 0, len(hs) - 2))
            f = (h - hs[i]) / (hs[i + 1] - hs[i])
            rows = (1.0 - f) * self.rao[:, i, :] + f * self.rao[:, i + 1, :]
        out = np.zeros((len(DOF_NAMES), len(w)), dtype=complex)
        freqs = self.frequencies_rad_s
        inside = (w >= freqs[0]) & (w <= freqs[-1])
        for d in range(len(DOF_NAMES)):
            out[d, inside] = np.interp(w[inside], freqs, rows[d].real) + 1j * np.interp(w[inside], freqs, rows[d].imag)
        if mirrored:
            for name in _MIRRORED:
                out[DOF_NAMES.index(name)] *= -1.0
        return out


def _fold_heading(heading_deg: float, headings) -> tuple:
    """(heading the table is read at, mirrored?): 360 - b for a 0-180 table."""
    h = float(heading_deg) % 360.0
    if h > 180.0 and float(np.max(headings)) <= 180.0:
        return 360.0 - h, True
    return h, False


def resolve_rao_path(name_or_path: str) -> Path:
    """A bundled RAO file's bare name (data/rao/) or a path."""
    path = Path(name_or_path)
    if not path.is_file() and (RAO_DIR / name_or_path).is_file():
        return RAO_DIR / name_or_path
    return path


def read_rao_table(name_or_path: str) -> RaoTable:
    """Reads an RAO CSV (``RAO_COLUMNS``; '#' lines are comments); RaoFileError names line and column."""
    path = resolve_rao_path(name_or_path)
    label = path.name
    if not path.is_file():
        raise RaoFileError([f"{name_or_path!r} does not exist (a bundled name is one of "
                            f"{sorted(p.name for p in RAO_DIR.glob('*.csv'))}, or give a path)"])
    problems, rows = [], []
    with open(path, newline="") as stream:
        lines = [(n, line) for n, line in enumerate(stream, start=1) if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise RaoFileError([f"{label}: no header line (columns {', '.join(RAO_COLUMNS)})"])
    header_no, header_line = lines[0]
    header = [c.strip() for c in next(csv.reader([header_line]))]
    missing = [c for c in RAO_COLUMNS if c not in header]
    if missing:
        raise RaoFileError([f"{label} line {header_no}: missing column(s) {', '.join(missing)}"])
    index = {c: header.index(c) for c in RAO_COLUMNS}
    for number, line in lines[1:]:
        cells = [c.strip() for c in next(csv.reader([line]))]
        if len(cells) != len(header):
            problems.append(f"{label} line {number}: {len(cells)} values, the header has {len(header)}")
            continue
        row = {}
        for column, k in index.items():
            try:
                value = float(cells[k])
            except ValueError:
                problems.append(f"{label} line {number}: {column}: {cells[k]!r} is not a number")
                continue
            if not math.isfinite(value):
                problems.append(f"{label} line {number}: {column}: {cells[k]!r} must be finite")
            elif column == "frequency_rad_s" and value <= 0:
                problems.append(f"{label} line {number}: {column}: {value:g} must be > 0")
            elif column == "heading_deg" and not 0.0 <= value <= 360.0:
                problems.append(f"{label} line {number}: {column}: {value:g} must be in [0, 360]")
            elif "_amplitude_" in column and value < 0:
                problems.append(f"{label} line {number}: {column}: {value:g} must be >= 0")
            row[column] = value
        if len(row) == len(index):
            rows.append((number, row))
    if not problems and not rows:
        problems.append(f"{label}: no data rows after the header (line {header_no})")
    if problems:
        raise RaoFileError(problems[:20] + ([f"... and {len(problems) - 20} more"] if len(problems) > 20 else []))
    return _table_from_rows(rows, label)


def _table_from_rows(rows, label: str) -> RaoTable:
    headings = sorted({r["heading_deg"] for _, r in rows})
    by_heading = {h: [(n, r) for n, r in rows if r["heading_deg"] == h] for h in headings}
    freqs = [r["frequency_rad_s"] for _, r in by_heading[headings[0]]]
    problems = []
    for h, entries in by_heading.items():
        f = [r["frequency_rad_s"] for _, r in entries]
        for (n, _), a, b in zip(entries[1:], f, f[1:]):
            if not b > a:
                problems.append(f"{label} line {n}: frequency_rad_s: {b:g} after {a:g} at heading {h:g}: "
                                "frequencies must increase within a heading")
        if len(f) < 2:
            problems.append(f"{label}: heading {h:g} deg has {len(f)} frequency row(s); at least 2 are needed")
        elif not problems and f != freqs:
            problems.append(f"{label} line {entries[0][0]}: heading {h:g} deg: its frequencies differ from "
                            f"heading {headings[0]:g} deg's (every heading needs the same frequencies)")
    if problems:
        raise RaoFileError(problems)
    rao = np.zeros((len(DOF_NAMES), len(headings), len(freqs)), dtype=complex)
    for i, h in enumerate(headings):
        for j, (_, r) in enumerate(by_heading[h]):
            for d, name in enumerate(DOF_NAMES):
                amp = r[f"{name}_amplitude_{RAO_UNITS[name]}"]
                if RAO_UNITS[name] == "deg_per_m":
                    amp = math.radians(amp)
                rao[d, i, j] = amp * np.exp(1j * math.radians(r[f"{name}_phase_deg"]))
    return RaoTable(np.array(freqs), np.array(headings), rao, label)


# --------------------------------------------------------------------------
# The bundled generic vessel: an analytic approximation, not a hydrodynamic result
# --------------------------------------------------------------------------
GENERIC_VESSEL = {
    "length_m": 100.0, "beam_m": 16.0, "draft_m": 6.0,
    # natural periods (s) and damping ratios: typical of a ~100 m vessel
    "heave_period_s": 7.0, "heave_damping": 0.20,
    "pitch_period_s": 6.5, "pitch_damping": 0.25,
    "roll_period_s": 11.0, "roll_damping": 0.08,
}


def _sinc(u):
    u = np.asarray(u, dtype=float)
    return np.sinc(u / np.pi)


def _first_moment_factor(u):
    """3 (sin u - u cos u) / u^3, -> 1 as u -> 0: the wave slope averaged over a length."""
    u = np.asarray(u, dtype=float)
    small = np.abs(u) < 1e-3
    safe = np.where(small, 1.0, u)
    return np.where(small, 1.0 - u * u / 10.0, 3.0 * (np.sin(safe) - safe * np.cos(safe)) / safe**3)


def generic_vessel_rao(w, heading_deg: float, g: float = 9.81) -> np.ndarray:
    """Complex RAOs (5, len(w)) of a generic 100 m x 16 m x 6 m vessel: strip-free, analytic.

    Deep water (k = w^2 / g). Each DOF follows the wave in long waves and is
    a one-degree oscillator near its natural period (``GENERIC_VESSEL``):

    - surge, sway: the surface particle's horizontal displacement
      (cos b, sin b; lag 90 deg), averaged over length and beam
      (sinc(k L cos b / 2) sinc(k B sin b / 2)), exp(-k T / 2) for the draft;
      no restoring, so no resonance;
    - heave: the elevation averaged as above, times exp(-k T) (Froude-Krylov
      at the keel), over 1 - r^2 + 2 i zeta r;
    - pitch: the wave slope along the ship (k cos b, lead 90 deg; positive
      pitch lowers the bow), averaged by 3 (sin u - u cos u) / u^3 with
      u = k L cos b / 2, same depth factor and oscillator;
    - roll: the slope across (k sin b, lag 90 deg; positive roll lifts port),
      averaged over the beam with the same factor, over the roll oscillator.

    A documented approximation for examples and tests, not the output of a
    hydrodynamic code: real vessels need their own RAOs (e.g. from WAMIT).
    """
    v = GENERIC_VESSEL
    w = np.asarray(w, dtype=float)
    b = math.radians(heading_deg)
    k = w * w / g
    kx, ky = k * math.cos(b), k * math.sin(b)
    along, across = _sinc(kx * v["length_m"] / 2), _sinc(ky * v["beam_m"] / 2)

    def oscillator(period, zeta):
        r = w * period / (2.0 * math.pi)
        return 1.0 / (1.0 - r * r + 2j * zeta * r)

    keel = np.exp(-k * v["draft_m"])
    mid = np.exp(-k * v["draft_m"] / 2)
    surge = -1j * math.cos(b) * along * across * mid
    sway = -1j * math.sin(b) * along * across * mid
    heave = along * across * keel * oscillator(v["heave_period_s"], v["heave_damping"])
    pitch = 1j * kx * _first_moment_factor(kx * v["length_m"] / 2) * across * keel * oscillator(
        v["pitch_period_s"], v["pitch_damping"])
    roll = -1j * ky * _first_moment_factor(ky * v["beam_m"] / 2) * along * keel * oscillator(
        v["roll_period_s"], v["roll_damping"])
    return np.array([surge, sway, heave, pitch, roll])


def write_rao_csv(path, frequencies, headings, rao_of_heading, header_comment: str = "") -> None:
    """Writes an RAO CSV of ``rao_of_heading(w, heading) -> (5, len(w)) complex`` (rad/m rotations)."""
    with open(path, "w", newline="") as stream:
        for line in header_comment.strip().splitlines():
            stream.write(f"# {line}\n" if line else "#\n")
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(RAO_COLUMNS)
        for h in headings:
            values = rao_of_heading(np.asarray(frequencies, dtype=float), h)
            for j, w in enumerate(frequencies):
                row = [f"{w:.4f}", f"{h:g}"]
                for d, name in enumerate(DOF_NAMES):
                    amp = abs(values[d, j])
                    if RAO_UNITS[name] == "deg_per_m":
                        amp = math.degrees(amp)
                    phase = math.degrees(np.angle(values[d, j])) if amp > 0 else 0.0
                    row += [f"{amp:.6g}", f"{phase:.3f}"]
                writer.writerow(row)


GENERIC_RAO_FREQUENCIES = np.round(np.arange(0.10, 3.0001, 0.05), 4)
GENERIC_RAO_HEADINGS = tuple(range(0, 181, 15))
GENERIC_RAO_COMMENT = """\
Generic ~100 m vessel (L 100 m, B 16 m, T 6 m): RAOs of an ANALYTIC APPROXIMATION,
not of a hydrodynamic code: shipcrane_drake.model.sea_spectra.generic_vessel_rao
(long-wave limits, length/beam averaging, one-degree oscillators with natural
periods heave 7.0 s, pitch 6.5 s, roll 11.0 s; docs/model.md "Irregular seas").
Written by sea_spectra.write_generic_rao_file(); tests check the file against it.
Columns: frequency rad/s; heading deg (wave travel from bow towards port: 0 following,
90 beam, 180 head); amplitudes m/m (surge, sway, heave), deg/m (pitch, roll);
phases deg, the motion's lead over the wave elevation at the base origin.
Frame x forward, y port, z up; 0-180 deg, 180-360 by symmetry."""


def write_generic_rao_file(path=None) -> Path:
    path = Path(path) if path is not None else RAO_DIR / GENERIC_RAO_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    write_rao_csv(path, GENERIC_RAO_FREQUENCIES, GENERIC_RAO_HEADINGS, generic_vessel_rao, GENERIC_RAO_COMMENT)
    return path
