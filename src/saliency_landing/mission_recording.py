"""What a mission writes to an MCAP recording at each control step, wherever it flies.

Shared by the simulated mission (:mod:`.runner`) and the companion computer's
(:mod:`.companion`): the controller's transitions and events as logs, and perception on the
step's down-camera frame (the saliency map; object boxes with their value, the tracked box and
the helipad circle with its d as image annotations). Times are mission seconds.
"""

from __future__ import annotations

from typing import Any

from .interfaces import recording as fmt
from .interfaces.recording import McapRecorder

DOWN_IMAGE = "/down_camera/image"
DOWN_SALIENCY = "/down_camera/saliency"
DOWN_ANNOTATIONS = "/down_camera/annotations"


def record_control(rec: McapRecorder, t: float, output: Any, *, framed: bool) -> None:
    """One control step's ``output`` (a ``mission.phases.ControllerOutput``) at ``t``.

    ``framed``: whether the step processed a down-camera frame (only then is perception
    recorded).
    """
    for tr in output.transitions:
        rec.log(t, f"{tr.source.value} -> {tr.target.value}: {tr.reason}", name="transition")
    for ev in output.events:
        detail = ", ".join(f"{k} = {v}" for k, v in ev.items() if k not in ("time_s", "event"))
        rec.log(t, f"{ev.get('event')}: {detail}", name="event")
    if not framed:
        return
    dbg = output.perception
    if dbg.maps is not None:
        rec.saliency(DOWN_SALIENCY, t, dbg.maps.saliency, frame_id="down_camera")
    boxes = [fmt.Box(o.box_px) for o in dbg.objects]
    texts = [fmt.Text((o.box_px[0], o.box_px[1] - 16), f"v = {o.value:.2f}") for o in dbg.objects]
    circles = []
    if dbg.track is not None and not dbg.track.lost:
        boxes.append(fmt.Box(dbg.track.box_px, color=(0.0, 0.9, 1.0, 1.0)))
    if dbg.detection is not None:
        det = dbg.detection
        circles.append(fmt.Circle(det.center_px, det.radius_px))
        x, y = det.center_px
        texts.append(fmt.Text((x + det.radius_px, y), f"helipad d = {det.dissimilarity:.2f}"))
    rec.annotations(DOWN_ANNOTATIONS, t, circles=circles, boxes=boxes, texts=texts)
