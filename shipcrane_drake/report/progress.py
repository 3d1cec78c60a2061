"""The report's progress display (the engine's :class:`RunProgress` titled "report") and a finished job's line."""

from shipcrane_drake.engine.progress import RunProgress


class ReportProgress(RunProgress):
    """The status line of ``shipcrane report`` and ``shipcrane faults``."""

    def __init__(self, total: int, stream=None, planned_s=None, title: str = "report"):
        super().__init__(total, stream=stream, planned_s=planned_s, title=title)


def finished_line(job, result: dict) -> str:
    """The line of a finished :class:`~shipcrane_drake.report.jobs.Job` and its result."""
    if result.get("status") != "ok":
        return f"{job.scenario} [{job.variant}] FAILED after {result.get('wall_time_s', 0):.1f} s: {result.get('error')}"
    m = result["metrics"]
    extra = ""
    if "mean_final_error_m" in m:
        extra = f", mean final error {1000 * m['mean_final_error_m']:.2f} mm"
    if "mean_percent_error" in m:
        extra = f", Eq. 4.4 error {m['mean_percent_error']:.2f} %"
    return (
        f"{job.scenario} [{job.variant}]: {result['wall_time_s']:.1f} s wall, {m['sim_time_s']:.1f} s simulated "
        f"({m['realtime_factor']:.2f}x real time), peak {100 * m['peak_translational_error_m']:.2f} cm{extra}, "
        + (f"targets {'met' if m['meets_targets'] else 'MISSED'}" if m.get("complete", True) or m.get("stop")
           else f"TRUNCATED at {m['sim_time_s']:.1f} s (targets judged over what ran)")
        + ("" if not result.get("figure_error") else f" (figures failed: {result['figure_error']})")
    )
