"""Helpers of the meshcat tests (tests/test_viewer*.py): a recorded page's commands."""

from __future__ import annotations

import base64
import re


def recorded_commands(html: str) -> list[dict]:
    """The meshcat commands a recorded page replays (its base64 blobs), decoded."""
    import umsgpack

    blobs = re.findall(r'^"([A-Za-z0-9+/=]+)",?$', html, re.M)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def animation_track(commands: list[dict], path: str, name: str) -> list:
    """The values of one animated property (``.position``, ...) of ``path``, frame by frame."""
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    (clip,) = [a["clip"] for a in anim["animations"] if a["path"] == path]
    (track,) = [t for t in clip["tracks"] if t["name"] == name]
    return [k["value"] for k in track["keys"]]
