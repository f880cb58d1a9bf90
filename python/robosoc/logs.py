"""Match logs as pandas DataFrames, and ``robosoc stats`` from Python.

:func:`read_log` reads a robosoc MCAP log (recovering what a damaged or cut log still holds,
like ``robosoc log repair``) into tidy tables, one row per object per frame, with the column
names of ``robosoc export --csv``:

- ``frames``: frame, time, capture_time, half, score_home, score_away, repositioned, …
- ``objects``: frame, time, source ("truth" or "tracked"), object ("robot" or "ball"), team,
  id (-1 for the ball), x, y, theta (NaN for the ball), vx, vy, omega, visible, …
- ``detections``: what vision reported (robot_id -1 and orientation NaN when unseen);
- ``commands``: frame, time, team, id, state_path, intent, wheel_left, wheel_right (m/s);
- ``events``: the referee's calls; ``changes``: the live controller's parameter changes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from . import _robosoc


@dataclass
class LogTables:
    """A log read into DataFrames."""

    metadata: Dict[str, Any]
    frames: Any
    objects: Any
    detections: Any
    commands: Any
    events: Any
    changes: Any
    #: What had to be repaired (None for a clean log).
    recovery: Optional[str] = None
    tables: List[str] = field(
        default_factory=lambda: ["frames", "objects", "detections", "commands", "events", "changes"]
    )

    def positions(self, source: str = "truth"):
        """The ``objects`` rows of one source (``truth`` or ``tracked``)."""
        return self.objects[self.objects["source"] == source].reset_index(drop=True)


def read_log(path) -> LogTables:
    """Reads a robosoc log into :class:`LogTables` of pandas DataFrames."""
    import pandas as pd

    meta, tables, recovery = _robosoc.read_log(str(path))
    frames = {name: pd.DataFrame(cols) for name, cols in tables.items()}
    for name in ("objects", "detections", "commands", "events", "changes"):
        df = frames[name]
        for col in ("source", "object", "team", "kind", "health"):
            if col in df.columns:
                df[col] = df[col].astype("category")
    return LogTables(metadata=meta, recovery=recovery, **frames)


def stats(
    path,
    source: str = "tracked",
    smoothing: str = "centred:5",
    start: Optional[str] = None,
    end: Optional[str] = None,
    ball_distance: Optional[float] = None,
    v_min: Optional[float] = None,
    max_speed: Optional[float] = None,
    preset: str = "auto",
    as_frame: bool = False,
):
    """The statistics of ``robosoc stats`` (Appendix C: distance, speeds, time on the ball,
    …) with the same calculator and defaults; ``start`` / ``end`` are the command's ``--from``
    and ``--to`` (a frame number or mm:ss). Returns the report as a dict, or with
    ``as_frame=True`` its per-robot rows as a DataFrame. Warnings go to :mod:`warnings`."""
    import warnings

    text, notes = _robosoc.stats_json(
        str(path), source, smoothing, start, end, ball_distance, v_min, max_speed, preset
    )
    for note in notes:
        warnings.warn(note, stacklevel=2)
    report = json.loads(text)
    if not as_frame:
        return report
    import pandas as pd

    return pd.json_normalize(report.get("robots", []))
