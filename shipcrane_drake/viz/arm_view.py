"""The 3D view of a run in Drake's Meshcat: live, or recorded into a replay.

``ArmView(meshcat)`` is the optional hook of ``build_diagram(config,
visualization=...)``. It adds, and only then (the default diagram is
untouched):

* a ``MeshcatVisualizer`` of the illustration geometry (the arm, fork tool
  and payload of ``urdf/``, the ship deck of ``add_ship_deck``), publishing
  at ``publish_period_s`` (30 Hz live, 25 Hz for replays);
* a :class:`PathTraceDrawer`, which draws the commanded Cartesian path and
  the actual end-effector trace as two lines and marks the singularity
  refusals of the resolved-rate IK, at ``trace_period_s`` (10 Hz).

Both traces are drawn in base coordinates, in a Meshcat frame that follows
the base, so on the moving deck they ride with the ship, as the commanded
path does (it is commanded in base coordinates, Sec. 2.3.1): the gap between
them is the tracking error the studies measure.

``record=True`` records every publish into Meshcat's animation;
:meth:`ArmView.write_replay` then writes Meshcat's self-contained static HTML
(three.js and the scene in one file; opens offline, no server) with an
overlay for a reader (:func:`replay_page`): a title (study, variant,
payload: :func:`replay_title`), the simulated time while it plays, and a
legend of the two paths.

Meshcat serves on localhost only (:func:`start_meshcat`); its URL is
``meshcat.web_url()``. Drake's Meshcat logs "Meshcat listening for
connections at URL" when it starts; a server started only to record a
replay (``announce=False``) does not, since nobody is to open it.
"""

from __future__ import annotations

import html
import logging
from pathlib import Path
from typing import Optional

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    Sphere,
)
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.perception import PointCloud
from pydrake.systems.framework import LeafSystem

from shipcrane_drake.model.urdf import ARM_MODEL_NAME

LIVE_PUBLISH_PERIOD_S = 1.0 / 30.0
REPLAY_PUBLISH_PERIOD_S = 1.0 / 25.0
TRACE_PERIOD_S = 0.1
VISUALIZER_PREFIX = "visualizer"
# Outside the visualizer's tree: objects added under a body's path there do
# not show in Drake 1.51's static replay, so the traces get their own frame.
TRACE_ROOT = f"/{ARM_MODEL_NAME}_traces"
COMMANDED_PATH = f"{TRACE_ROOT}/commanded_path"
ACTUAL_PATH = f"{TRACE_ROOT}/end_effector_trace"
REFUSAL_MARKER = f"{TRACE_ROOT}/singularity_refusal"
SCENE_ROOT = f"/drake/{VISUALIZER_PREFIX}"  # the visualizer's tree
TRACE_POINT_SIZE_M = 0.04  # WebGL draws lines 1 pixel wide whatever their width: points show better
COMMANDED_RGBA = Rgba(0.10, 0.35, 0.95, 1.0)
ACTUAL_RGBA = Rgba(0.90, 0.15, 0.10, 1.0)
REFUSAL_RGBA = Rgba(1.0, 0.0, 0.0, 0.6)


def start_meshcat(port: Optional[int] = None, announce: bool = True) -> Meshcat:
    """A Meshcat server bound to localhost (Drake's default is every interface).

    ``announce=False``: without Drake's "Meshcat listening for connections at
    URL" (a server that only records a replay is not one to open). Drake logs
    it at INFO through the "drake" Python logger, whose level pydrake passes
    to its C++ logger; the level is lowered while the server starts only.
    """
    params = MeshcatParams(host="localhost")
    if port is not None:
        params.port = int(port)
    if announce:
        return Meshcat(params)
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(max(logging.WARNING, level))
    try:
        return Meshcat(params)
    finally:
        logger.setLevel(level)


def _css_colour(rgba: Rgba) -> str:
    return f"rgb({round(255 * rgba.r())}, {round(255 * rgba.g())}, {round(255 * rgba.b())})"


def replay_title(metrics: dict) -> str:
    """The replay's title from a run's metrics: study, scenario, variant and payload."""
    kg = metrics.get("payload_kg")
    payload = f"{metrics.get('payload', '?')} payload" + (f" ({kg:.0f} kg)" if kg is not None else "")
    study = metrics.get("study")
    return (f"{study + ' ' if study else ''}{metrics.get('scenario', 'run')} [{metrics.get('variant', '-')}]: "
            f"{payload}")


REPLAY_OVERLAY_ID = "shipcrane-replay"
REPLAY_TIME_ID = "shipcrane-replay-time"
REPLAY_LEGEND_ID = "shipcrane-replay-legend"


def replay_page(static_html: str, title: str, duration_s: Optional[float] = None) -> str:
    """Meshcat's static page with a reader's overlay (top left; Meshcat's
    controls are top right): ``title``, the simulated time of the frame shown
    (Meshcat's animation clock: its time is the simulated time, the recording
    runs at the publish rate from t = 0), updated while it plays or is
    scrubbed, and a legend of the commanded (blue) and actual (red) paths. The
    page's ``<title>`` becomes ``title`` too. ``replay.html#t=12.5`` opens it
    paused at 12.5 s (a link to a moment)."""
    total = f" / {duration_s:.1f} s" if duration_s else ""
    overlay = f"""
<div id="{REPLAY_OVERLAY_ID}" style="position:fixed;top:10px;left:10px;z-index:10;max-width:55vw;
 font:14px/1.35 system-ui,sans-serif;color:#111;background:rgba(255,255,255,0.85);padding:8px 12px;
 border-radius:6px;box-shadow:0 1px 4px rgba(0,0,0,0.25);pointer-events:none">
 <div style="font-weight:600;font-size:15px">{html.escape(title)}</div>
 <div>simulated time <span id="{REPLAY_TIME_ID}" style="font-variant-numeric:tabular-nums;font-weight:600">t = 0.00 s</span>{total}</div>
 <div id="{REPLAY_LEGEND_ID}" style="margin-top:4px">
  <span style="display:inline-block;width:22px;height:4px;vertical-align:middle;background:{_css_colour(COMMANDED_RGBA)}"></span>
  commanded path &nbsp;
  <span style="display:inline-block;width:22px;height:4px;vertical-align:middle;background:{_css_colour(ACTUAL_RGBA)}"></span>
  actual end-effector path
 </div>
</div>
<script>
(function () {{
  var shown = document.getElementById("{REPLAY_TIME_ID}");
  var wanted = /(?:^#|&)t=([0-9.]+)/.exec(window.location.hash);  // replay.html#t=12.5: paused at 12.5 s
  var seek = wanted ? parseFloat(wanted[1]) : null;
  function tick() {{
    var animator = (typeof viewer !== "undefined" && viewer) ? viewer.animator : null;
    if (animator && animator.actions.length) {{
      if (seek !== null) {{
        animator.pause();
        animator.seek(seek);
        seek = null;
      }}
      var t = animator.actions.reduce(function (m, a) {{ return Math.max(m, a.time); }}, 0);
      shown.textContent = "t = " + (isFinite(t) ? t : 0).toFixed(2) + " s";
    }}
    window.requestAnimationFrame(tick);
  }}
  tick();
}})();
</script>
"""
    page = static_html.replace("<title>Drake MeshCat</title>", f"<title>{html.escape(title)}</title>", 1)
    at = page.rfind("</body>")
    if at < 0:
        return page + overlay
    return page[:at] + overlay + page[at:]


def set_default_camera(meshcat: Meshcat, ship: bool = False) -> None:
    """A three-quarter view from the front left of the arm at pose A."""
    scale = 1.4 if ship else 1.0
    target = np.array([1.6, 0.3, 0.1])
    meshcat.SetCameraPose(camera_in_world=target + scale * np.array([-0.9, -2.9, 1.3]), target_in_world=target)


class PathTraceDrawer(LeafSystem):
    """Draws the commanded path and the end-effector trace in Meshcat.

    Not a block of the thesis: a viewer. Every ``period_s`` (a periodic
    publish event, so it costs nothing between samples) it appends the
    commanded position p_ref (the integral of the operator's command,
    ``ResolvedRateIK.x_reference``; blue) and the end-effector position FK(q)
    (Table A.1 kinematics; red), both in base coordinates, to two traces (a
    polyline and its sample points), and shows a red sphere at the tool while
    the IK refuses a step near the singularity (Sec. 2.3.3;
    ``ResolvedRateIK.status[0]``). The traces hang in a Meshcat frame that
    follows the base (``frame_period_s``; on the moving deck they ride with
    the ship, as the commanded path does: it is commanded in base
    coordinates, Sec. 2.3.1). With a recording (``animation``, the
    visualizer's) the frame's pose and the sphere are recorded too.

    Input ports:
        joint_state (12): measured q (6; rad, m for joint 3) then v (6).
        x_reference (12): commanded path, p (3, m) then R row-major (9).
        ik_status (2): [singularity refused, joint limit] (0/1).
        body_poses (abstract): the plant's body poses (for the base's).
    """

    def __init__(self, meshcat: Meshcat, controller_model, base_body_index,
                 period_s: float = TRACE_PERIOD_S, frame_period_s: float = LIVE_PUBLISH_PERIOD_S,
                 animation=None, moving_base: bool = False):
        super().__init__()
        for name, value in (("period_s", period_s), ("frame_period_s", frame_period_s)):
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"PathTraceDrawer: {name} = {value} must be > 0 (s)")
        self._meshcat = meshcat
        self._model = controller_model
        self._base = int(base_body_index)
        self._animation = animation
        self._state = self.DeclareVectorInputPort("joint_state", 12)
        self._reference = self.DeclareVectorInputPort("x_reference", 12)
        self._status = self.DeclareVectorInputPort("ik_status", 2)
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._publish)
        if moving_base:  # a fixed base leaves the frame at the identity
            self.DeclarePeriodicPublishEvent(frame_period_s, 0.0, self._publish_frame)
        self.commanded = []
        self.actual = []
        self.refusal_times = []
        self._marker_ready = False
        self._marker_visible = False

    def _publish_frame(self, context) -> None:
        X_WB = self._poses.Eval(context)[self._base]
        # The view follows the base's translation (not its rotation, so the
        # deck is seen pitching and rolling): the whole scene is shifted by
        # -p_WB. Table 4.7's heave moves the deck by tens of metres, out of
        # any fixed view.
        X_shift = RigidTransform(-X_WB.translation())
        X_traces = X_shift @ X_WB
        if self._animation is None:
            self._meshcat.SetTransform(SCENE_ROOT, X_shift)
            self._meshcat.SetTransform(TRACE_ROOT, X_traces)
        else:
            # Recording: in the animation only. Live transforms of these
            # paths beside their animated tracks make the static page never
            # settle in Chromium (Drake 1.51), so a recorded run's live view
            # does not follow the deck.
            frame = self._animation.frame(context.get_time())
            self._animation.SetTransform(frame, SCENE_ROOT, X_shift)
            self._animation.SetTransform(frame, TRACE_ROOT, X_traces)

    def _publish(self, context) -> None:
        t = context.get_time()
        q = self._state.Eval(context)[:6]
        reference = self._reference.Eval(context)
        X_BE = self._model.end_effector_pose(q)
        self.commanded.append(reference[:3].copy())
        self.actual.append(X_BE.translation())
        if len(self.actual) >= 2:
            for path, points, rgba in ((COMMANDED_PATH, self.commanded, COMMANDED_RGBA),
                                       (ACTUAL_PATH, self.actual, ACTUAL_RGBA)):
                xyz = np.array(points).T
                self._meshcat.SetLine(f"{path}/line", xyz, 2.0, rgba)
                cloud = PointCloud(xyz.shape[1])
                cloud.mutable_xyzs()[:] = xyz
                self._meshcat.SetObject(f"{path}/points", cloud, TRACE_POINT_SIZE_M, rgba)
        refused = self._status.Eval(context)[0] > 0.5
        if refused:
            self.refusal_times.append(t)
        if not self._marker_ready:
            self._meshcat.SetObject(REFUSAL_MARKER, Sphere(0.25), REFUSAL_RGBA)
            self._marker_ready = True
            self._set_marker(False, t)
        if refused:
            self._meshcat.SetTransform(REFUSAL_MARKER, X_BE)
            if self._animation is not None:
                self._animation.SetTransform(self._animation.frame(t), REFUSAL_MARKER, X_BE)
        if refused != self._marker_visible:
            self._set_marker(refused, t)

    def _set_marker(self, visible: bool, t: float) -> None:
        self._marker_visible = visible
        if self._animation is not None:
            self._animation.SetProperty(self._animation.frame(t), REFUSAL_MARKER, "visible", visible)
        self._meshcat.SetProperty(REFUSAL_MARKER, "visible", visible)


class ArmView:
    """The 3D view of a run; pass it to ``build_diagram(config, visualization=view)``.

    Args:
        meshcat: the server (:func:`start_meshcat`).
        publish_period_s: the visualizer's publish period (the replay's frame rate).
        trace_period_s: how often the two path lines grow.
        record: record the run for :meth:`write_replay`.
    """

    def __init__(self, meshcat: Meshcat, publish_period_s: float = LIVE_PUBLISH_PERIOD_S,
                 trace_period_s: float = TRACE_PERIOD_S, record: bool = False):
        for name, value in (("publish_period_s", publish_period_s), ("trace_period_s", trace_period_s)):
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"ArmView.{name}: {value} must be > 0 (s)")
        self.meshcat = meshcat
        self.publish_period_s = float(publish_period_s)
        self.trace_period_s = float(trace_period_s)
        self.record = record
        self.visualizer: Optional[MeshcatVisualizer] = None
        self.tracer: Optional[PathTraceDrawer] = None
        self.commanded_points: list = []  # kept by detach()
        self.actual_points: list = []

    def add_to_builder(self, builder, plant, scene_graph, arm, controller_model, systems: dict,
                       ship: bool = False) -> dict:
        """Adds the viewer's systems (``systems``: the diagram's, by name); returns the added ones by role."""
        self.meshcat.Delete()
        params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=self.publish_period_s,
                                         prefix=VISUALIZER_PREFIX)
        self.visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, self.meshcat, params)
        if self.record:
            self.visualizer.StartRecording(set_transforms_while_recording=True)
        base = plant.GetBodyByName("base", arm).index()
        animation = self.visualizer.get_mutable_recording() if self.record else None
        tracer = PathTraceDrawer(self.meshcat, controller_model, base, self.trace_period_s,
                                 frame_period_s=self.publish_period_s, animation=animation, moving_base=ship)
        tracer.set_name("PathTraceDrawer")
        self.tracer = builder.AddSystem(tracer)
        builder.Connect(plant.get_body_poses_output_port(), tracer.GetInputPort("body_poses"))
        builder.Connect(plant.get_state_output_port(arm), tracer.GetInputPort("joint_state"))
        builder.Connect(systems["ResolvedRateIK"].GetOutputPort("x_reference"), tracer.GetInputPort("x_reference"))
        builder.Connect(systems["ResolvedRateIK"].GetOutputPort("status"), tracer.GetInputPort("ik_status"))
        set_default_camera(self.meshcat, ship)
        return {"meshcat_visualizer": self.visualizer, "path_tracer": self.tracer}

    def finish(self) -> None:
        """Ends the recording (if any) and makes it the scene's animation."""
        if self.record and self.visualizer is not None:
            self.visualizer.StopRecording()
            self.visualizer.PublishRecording()

    def detach(self) -> None:
        """Forgets the diagram's systems: ``simulate`` frees the diagram after a run
        (``DiagramHandles.release``), and calls :meth:`finish` before that, so the
        recording is published while its systems exist. The Meshcat scene stays,
        and so do the drawn points (``commanded_points``, ``actual_points``:
        base coordinates, m, one per trace period)."""
        if self.tracer is not None:
            self.commanded_points = list(self.tracer.commanded)
            self.actual_points = list(self.tracer.actual)
        self.visualizer = None
        self.tracer = None

    def static_html(self) -> str:
        return self.meshcat.StaticHtml()

    def write_replay(self, path, title: str = "shipcrane_drake replay", duration_s: Optional[float] = None) -> Path:
        """Writes the recorded run as one self-contained HTML file, with the
        overlay of :func:`replay_page` (``title``: :func:`replay_title`;
        ``duration_s``: the simulated time, shown beside the clock)."""
        self.finish()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(replay_page(self.static_html(), title, duration_s))
        return path
