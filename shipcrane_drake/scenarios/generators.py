"""Generated command segments: the square wave (Sec. 4.3.3) and the random moves (Sec. 4.3.4).

Pure functions of their specs (``SquareWave``, ``Repeatability`` in
``scenarios/scenario.py``), and the checks that must pass before generating
(or the generation would hang or divide by zero).
"""

import math

import numpy as np

from shipcrane_drake.config.commands import CommandSegment, duration_for_peak_speed, peak_speed

from shipcrane_drake.checks.config_checks import MAX_SEGMENT_S

MAX_GENERATED_MOVES = 1000  # repeatability.count, square_wave.cycles
MAX_DEPARTURE_M = 1.0  # repeatability.mean_departure_m (the thesis's 8.6 cm; reach ~3 m)


def generator_problems(scenario) -> list:
    """Problems of ``scenario.square_wave`` and ``scenario.repeatability`` that must be
    caught before the commands are generated (or the generation would hang or
    divide by zero)."""
    out = []
    sw = scenario.square_wave
    if sw is not None:
        if len(sw.axis) != 3 or not any(v != 0 for v in sw.axis):
            out.append(f"square_wave.axis: {sw.axis} must be 3 numbers, not all zero")
        if not 1 <= sw.cycles <= MAX_GENERATED_MOVES:
            out.append(f"square_wave.cycles: {sw.cycles} must be in [1, {MAX_GENERATED_MOVES}]")
        if not sw.frequency_hz > 0:
            out.append(f"square_wave.frequency_hz: {sw.frequency_hz} must be > 0 (Hz)")
        elif 0.5 / sw.frequency_hz > MAX_SEGMENT_S:
            out.append(f"square_wave.frequency_hz: {sw.frequency_hz} Hz: a half-period over {MAX_SEGMENT_S:g} s")
    rp = scenario.repeatability
    if rp is not None:
        if not 1 <= rp.count <= MAX_GENERATED_MOVES:
            out.append(f"repeatability.count: {rp.count} must be in [1, {MAX_GENERATED_MOVES}]")
        if not 0 < rp.mean_departure_m <= MAX_DEPARTURE_M:
            out.append(
                f"repeatability.mean_departure_m: {rp.mean_departure_m} must be in (0, {MAX_DEPARTURE_M:g}] m "
                "(the thesis: 0.086 m)"
            )
        if not rp.peak_speed_m_s > 0:
            out.append(f"repeatability.peak_speed_m_s: {rp.peak_speed_m_s} must be > 0 (m/s; the thesis: 0.05)")
        elif 0 < rp.mean_departure_m <= MAX_DEPARTURE_M and 1.5 * rp.mean_departure_m / rp.peak_speed_m_s / 0.75 > MAX_SEGMENT_S:
            out.append(f"repeatability.peak_speed_m_s: {rp.peak_speed_m_s} m/s makes moves longer than {MAX_SEGMENT_S:g} s")
        if rp.settle_s < 0 or rp.settle_s > MAX_SEGMENT_S:
            out.append(f"repeatability.settle_s: {rp.settle_s} must be in [0, {MAX_SEGMENT_S:g}] s")
        if rp.seed < 0:
            out.append(f"repeatability.seed: {rp.seed} must be >= 0")
    return out


def square_wave_commands(sw) -> list[CommandSegment]:
    """Edges of a square wave: +A, then alternately -A, +A ... (2 per cycle)."""
    axis = np.asarray(sw.axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    half = 0.5 / sw.frequency_hz
    commands = []
    for k in range(2 * sw.cycles):
        sign = 1.0 if k % 2 == 0 else -1.0
        commands.append(
            CommandSegment(
                name=f"edge-{k + 1}",
                mode="cartesian",
                duration_s=sw.transition_s,
                settle_s=half - sw.transition_s,
                translation_m=(sign * sw.amplitude_m * axis).tolist(),
            )
        )
    return commands


def repeatability_commands(rp, profile=None, ramp_fraction=None) -> list[CommandSegment]:
    """Seeded random out-and-back moves (Sec. 4.3.4).

    ``profile``, ``ramp_fraction``: the moves' velocity profile (None: the
    CommandSegment defaults, a trapezoid with ramps of 0.25); each move's
    duration gives ``rp.peak_speed_m_s`` with it.
    """
    shape = {}
    if profile is not None:
        shape["profile"] = profile
    if ramp_fraction is not None:
        shape["ramp_fraction"] = float(ramp_fraction)
    form = CommandSegment(**shape)  # the profile's fields, defaults filled in
    rng = np.random.default_rng(rp.seed)
    commands = []
    for k in range(rp.count):
        direction = rng.standard_normal(3)
        direction /= np.linalg.norm(direction)
        distance = rp.mean_departure_m * rng.uniform(0.5, 1.5)
        duration = duration_for_peak_speed(distance, rp.peak_speed_m_s, form.profile, form.ramp_fraction)
        assert math.isclose(peak_speed(distance, duration, form.profile, form.ramp_fraction), rp.peak_speed_m_s)
        out = (distance * direction).tolist()
        back = (-distance * direction).tolist()
        commands.append(CommandSegment(name=f"out-{k + 1}", mode="cartesian", duration_s=duration, translation_m=out,
                                       **shape))
        commands.append(
            CommandSegment(name=f"back-{k + 1}", mode="cartesian", duration_s=duration, settle_s=rp.settle_s,
                           translation_m=back, **shape)
        )
    return commands
