"""The live teaching feed: robot pose, recorded path, state, events, keep-off point, camera JPEG.

The front end that drives the service (the simulator's ``--web`` mode, the ROS node) calls
``frame`` after each ``on_frame``, under the service's lock; the service's notifications come in
through ``on_note``. Messages go out at most ``LIVE_HZ`` per second and camera images at most
``CAMERA_HZ`` (wall clock: at 10x simulated speed the page must not get 10x the traffic).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np

LIVE_HZ = 10.0
CAMERA_HZ = 4.0
EVENTS_KEPT = 12
JPEG_QUALITY = 70


class LiveFeed:
    """See the module docstring. ``publish`` gets {"type": "live", ...} messages."""

    def __init__(self, service: Any, publish: Callable[[dict[str, Any]], None]) -> None:
        self.service = service
        self.publish = publish
        self.pose: tuple[float, float, float] | None = None
        self.t: float | None = None
        self.events: deque[dict[str, Any]] = deque(maxlen=EVENTS_KEPT)
        self.outcome = ""
        self.sent = 0
        self._last_live = -1.0
        self._last_camera = -1.0
        self._jpeg: bytes = b""
        self.camera_seq = 0
        self._jpeg_lock = threading.Lock()  # the page reads the JPEG without the service's lock

    def on_note(self, note: Any) -> None:
        if note.kind == "events":
            for e in note.data.get("events", ()):
                self.events.appendleft({"t": note.data.get("t"), **e})
        elif note.kind == "outcome":
            self.outcome = str(note.data.get("outcome", ""))
            self.events.appendleft({"t": self.t, "kind": "outcome", "detail": self.outcome})
        elif note.kind == "state":
            self._last_live = -1.0  # a state change goes out with the next frame

    def frame(self, t: float, pose: Any, image: Any = None, force: bool = False) -> None:
        """One processed frame: ``pose`` a Pose2D (or None), ``image`` the camera frame (H, W) or
        (H, W, 3) uint8, or None."""
        now = time.monotonic()
        self.t = float(t)
        if pose is not None:
            self.pose = (float(pose.x), float(pose.y), float(pose.theta))
        if image is not None and now - self._last_camera >= 1.0 / CAMERA_HZ:
            self._last_camera = now
            jpeg = self._encode(image)
            with self._jpeg_lock:
                self._jpeg = jpeg
                self.camera_seq += 1
        if force or now - self._last_live >= 1.0 / LIVE_HZ:
            self._last_live = now
            self.sent += 1
            self.publish(self.snapshot())

    def snapshot(self) -> dict[str, Any]:
        s = self.service
        path = s.recording()
        seed = s.keep_off_point()
        return {
            "type": "live",
            "t": self.t,
            "state": s.state_text(),
            "waiting_for": s.waiting_for(),
            "pose": self.pose,
            "path": [] if path is None else np.round(np.asarray(path, dtype=np.float64), 4).tolist(),
            "keep_off_point": None if seed is None else [round(float(seed[0]), 4), round(float(seed[1]), 4)],
            "events": list(self.events),
            "outcome": self.outcome,
            "camera": self.camera_seq,
        }

    def camera_jpeg(self) -> bytes:
        with self._jpeg_lock:
            return self._jpeg

    def _encode(self, image: Any) -> bytes:
        import cv2

        raw = np.asarray(image, dtype=np.uint8)
        img: Any = cv2.cvtColor(raw, cv2.COLOR_GRAY2BGR) if raw.ndim == 2 else raw.copy()
        session = getattr(self.service, "session", None)
        iface = getattr(session, "interface", None)
        chosen = getattr(iface, "last_chosen", None)
        # The detected cube faces, as the interface saw them (chosen one thick, in yellow).
        for det in getattr(iface, "last_detections", ()):
            corners = np.asarray(det.corners, dtype=np.float64).reshape(-1, 1, 2).round().astype(np.int32)
            is_chosen = chosen is not None and int(det.marker_id) == int(chosen.marker_id)
            colour = (0, 220, 255) if is_chosen else (60, 200, 60)
            cv2.polylines(img, [corners], True, colour, 3 if is_chosen else 2)
            x, y = corners[0, 0]
            cv2.putText(img, str(int(det.marker_id)), (int(x), int(y) - 4), cv2.FONT_HERSHEY_SIMPLEX, 0.6, colour, 2)
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        return bytes(buf) if ok else b""
