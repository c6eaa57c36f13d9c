"""The benchmark's log of finished episodes (``OUT/episodes.jsonl``), what ``truckgym benchmark
--resume`` reuses.

Each line is one episode as it ended: ``{"key": ..., "row": ...}``, the row of
``episodes.csv`` under the key of what it depends on (:func:`episode_key`: the controller
spec, the SHA-256 of its model and VecNormalize files, the env id and arguments, the reset seed
and the package version; not the scenario's index, so a changed suite or a model retrained
under the same path is driven again). Episodes are deterministic, so a logged row is the row
that driving again would give. A line cut off by a stop is ignored when read, and ended before
the next one is appended, so that the next one stands alone.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

from truckgym.agents.policy import LEARNT, REFERENCES, reference_model_path
from truckgym.agents.suites import Scenario

#: the log of finished episodes in ``--out``, one JSON line each: what ``--resume`` reuses
EPISODE_LOG = "episodes.jsonl"


def model_files(spec: str) -> list[Path]:
    """The files that a learnt controller's episodes depend on (model and VecNormalize)."""
    head, _, rest = spec.partition(":")
    if head in REFERENCES:
        try:
            path = reference_model_path(head)
        except ValueError:
            return []
    elif head in LEARNT and rest:
        path = Path(rest.partition(":")[0])
        path = path / "model.zip" if path.is_dir() else path
    else:
        return []
    return [p for p in (path, path.with_name("vecnormalize.pkl")) if p.is_file()]


@functools.cache
def _file_digest(path: str, size: int, mtime_ns: int) -> str:
    # size and mtime in the cache key: a file saved again is read again
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def episode_key(spec: str, sc: Scenario) -> str:
    """What an episode's row depends on, as a string: the controller spec and the content of its
    model files, the env id, its arguments and the reset seed (not the scenario's index, so a
    changed suite cannot reuse a row), and the package version."""
    from truckgym import __version__

    files = []
    for p in model_files(spec):
        st = p.stat()
        files.append(_file_digest(str(p), st.st_size, st.st_mtime_ns))
    key = {
        "controller": spec,
        "models": files,
        "env": sc.env,
        "kwargs": sorted((k, repr(v)) for k, v in sc.kwargs.items()),
        "seed": sc.seed,
        "truckgym": __version__,
    }
    return json.dumps(key, sort_keys=True)


def read_log(path: Path) -> dict[str, dict]:
    """The rows of an episode log by key; a last line cut off by a stop is ignored."""
    rows = {}
    with path.open(encoding="utf-8") as f:
        for line in f:
            try:
                item = json.loads(line)
            except json.JSONDecodeError:  # the line being written when the run was stopped
                continue
            rows[item["key"]] = item["row"]
    return rows


class EpisodeLog:
    """The episode log at ``path``, open for appending: with ``resume`` the rows it already
    holds are in :attr:`rows` (by key) and new episodes are appended after them; without, it
    starts afresh."""

    def __init__(self, path: Path, resume: bool = False):
        self.rows: dict[str, dict] = read_log(path) if resume and path.is_file() else {}
        path.parent.mkdir(parents=True, exist_ok=True)
        self._file = path.open("a" if resume else "w", encoding="utf-8")
        if resume and self._file.tell() > 0:
            with path.open("rb") as f:
                f.seek(-1, 2)
                cut = f.read(1) != b"\n"
            if cut:  # end the line the stop cut off, so that the next one stands alone
                self._file.write("\n")

    def append(self, key: str, row: dict) -> None:
        """Log one finished episode at once (flushed: a stop loses only the ones in flight)."""
        self._file.write(json.dumps({"key": key, "row": row}) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()


__all__ = ["EPISODE_LOG", "LEARNT", "EpisodeLog", "episode_key", "model_files", "read_log"]
