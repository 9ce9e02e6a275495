"""Checkpoints of a run in progress, and the code version.

A checkpoint is one ``.npz`` file (numpy's zip of arrays, read with
``allow_pickle=False``) holding

* ``state/<name>``: every array and scalar of ``System.state()`` (positions,
  velocities, orientations, carried forces, neighbour list, warm starts),
  enough for a bit-for-bit continuation;
* ``series/<name>``: the measurement time series so far, and ``strain``, the
  strain of each sample;
* ``meta``: a JSON document with the scene, the run specification, where the
  initial state came from, a SHA-256 ``identity`` of those three, the code
  version and source hash, the progress counters (steps done, wall time
  spent, number of resumes), and a SHA-256 ``checksum`` of every array.

It is written to a temporary file in the same folder, flushed to disk, and
moved over the old checkpoint with ``os.replace`` (atomic on POSIX), so a
process killed at any moment leaves either the previous checkpoint or the new
one, never a partial file.

``load`` refuses, with a one-line ``CheckpointError`` that names the file and
says why, a file that is unreadable, truncated or corrupt (zip CRC or array
checksum), of another format version, written by another code version (the
SHA-256 of the source files of ``engine`` and ``timeseries`` differs), or of
another scene (naming the first parameter that differs), run specification or
initial state. Every message ends with the hint to start over with
``--restart``.
"""
import hashlib
import json
import os
import subprocess
import zipfile
from functools import lru_cache
from pathlib import Path

import numpy as np

#: Version of the checkpoint layout.
FORMAT_VERSION = 1

_PACKAGE_ROOT = Path(__file__).resolve().parent.parent
#: Source files whose content defines the code version of a checkpoint.
_SOURCE_GLOBS = ("engine/**/*.py", "timeseries/*.py")  # engine/run/ too
RESTART_HINT = "use --restart to start over"


class CheckpointError(RuntimeError):
    """A checkpoint cannot be used (one-line message)."""


@lru_cache(maxsize=1)
def source_hash():
    """SHA-256 of the Python sources of ``engine`` and ``timeseries`` (the
    statistics of a run's summary, and its stopping rules)."""
    digest = hashlib.sha256()
    for pattern in _SOURCE_GLOBS:
        for path in sorted(_PACKAGE_ROOT.glob(pattern)):
            digest.update(path.relative_to(_PACKAGE_ROOT).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


@lru_cache(maxsize=1)
def code_version():
    """Package version, plus the git commit (and ``.dirty`` when the
    working tree differs from it) when run from a git checkout, plus the
    first 12 hex digits of ``source_hash``: ``0.1.0+g426f510.dirty.src1a2b...``."""
    try:
        from importlib.metadata import version
        package = version("shearjam")
    except Exception:  # noqa: BLE001 - not installed: still a version
        package = "unknown"
    parts = [package]
    git_dir = _PACKAGE_ROOT / ".git"
    if git_dir.exists():
        try:
            commit = subprocess.run(
                ["git", "-C", str(_PACKAGE_ROOT), "rev-parse", "--short=12", "HEAD"],
                capture_output=True, text=True, timeout=10, check=True).stdout.strip()
            dirty = subprocess.run(
                ["git", "-C", str(_PACKAGE_ROOT), "status", "--porcelain", "--",
                 "engine", "timeseries", "analysis"],
                capture_output=True, text=True, timeout=10, check=True).stdout.strip()
            parts.append(f"g{commit}" + (".dirty" if dirty else ""))
        except (OSError, subprocess.SubprocessError):
            pass
    parts.append(f"src{source_hash()[:12]}")
    return parts[0] + "+" + ".".join(parts[1:])


def identity_hash(document):
    """SHA-256 of a JSON-able document (sorted keys; floats by repr)."""
    return hashlib.sha256(json.dumps(document, sort_keys=True).encode()).hexdigest()


def _checksum(arrays):
    digest = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        digest.update(name.encode())
        digest.update(str(a.dtype).encode())
        digest.update(str(a.shape).encode())
        digest.update(a.tobytes())
    return digest.hexdigest()


def save(path, state, series, meta):
    """Write a checkpoint atomically (module docstring).

    ``state``: ``System.state()``; ``series``: name -> array (sample index
    first); ``meta``: JSON-able dict (``format``, ``checksum`` are added).
    """
    path = Path(path)
    arrays = {}
    for name, value in state.items():
        arrays[f"state/{name}"] = np.asarray(value)
    for name, value in series.items():
        arrays[f"series/{name}"] = np.asarray(value)
    meta = dict(meta)
    meta["format"] = FORMAT_VERSION
    meta["checksum"] = _checksum(arrays)
    arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    try:  # make the rename itself durable
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError:
        pass


def load(path):
    """Read and check a checkpoint. Returns ``(state, series, meta)``.

    Raises ``CheckpointError`` for an unreadable, truncated or corrupt file.
    The scene, specification and code version are checked by ``check``.
    """
    path = Path(path)
    magic = _magic(path) if path.is_file() else b""
    if magic and magic != b"PK\x03\x04":
        # e.g. a netCDF or .npy file given as the checkpoint: say so, not "pickled data"
        raise CheckpointError(f"checkpoint {path} is not a checkpoint (not an .npz "
                              f"archive); {RESTART_HINT}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except FileNotFoundError:
        raise CheckpointError(f"checkpoint {path} does not exist") from None
    except (zipfile.BadZipFile, ValueError, EOFError, OSError, KeyError,
            zipfile.LargeZipFile) as error:
        raise CheckpointError(
            f"checkpoint {path} is unreadable (corrupt or truncated: "
            f"{_one_line(error)}); {RESTART_HINT}") from None
    if "meta" not in arrays:
        raise CheckpointError(f"checkpoint {path} is corrupt (no metadata); "
                              f"{RESTART_HINT}")
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (ValueError, TypeError) as error:
        raise CheckpointError(f"checkpoint {path} is corrupt (metadata: "
                              f"{_one_line(error)}); {RESTART_HINT}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format {meta.get('format') if isinstance(meta, dict) else '?'}"
            f", this code reads format {FORMAT_VERSION}; {RESTART_HINT}")
    if meta.get("checksum") != _checksum(arrays):
        raise CheckpointError(f"checkpoint {path} is corrupt (checksum mismatch); "
                              f"{RESTART_HINT}")
    state = {}
    series = {}
    for name, value in arrays.items():
        group, _, key = name.partition("/")
        if group == "state":
            state[key] = value.item() if value.ndim == 0 else value
        elif group == "series":
            series[key] = value
    return state, series, meta


def _magic(path):
    """The first four bytes of a file (a zip archive starts with ``PK\\3\\4``)."""
    try:
        with open(path, "rb") as handle:
            return handle.read(4)
    except OSError:
        return b""


def _one_line(error):
    return " ".join(str(error).split()) or type(error).__name__


def check(path, meta, scene_dict, spec_dict, init_dict):
    """Refuse a checkpoint of another code version, scene, specification or
    initial state (``CheckpointError`` naming what differs)."""
    if meta.get("source_hash") != source_hash():
        raise CheckpointError(
            f"checkpoint {path} was written by code version "
            f"{meta.get('code_version')}, this is {code_version()}; {RESTART_HINT}")
    for label, theirs, ours in (("scene", meta.get("scene", {}), scene_dict),
                                ("run specification", meta.get("spec", {}), spec_dict),
                                ("initial state", meta.get("init", {}), init_dict)):
        for key in sorted(set(theirs) | set(ours)):
            if theirs.get(key) != ours.get(key):
                raise CheckpointError(
                    f"checkpoint {path} is from a different {label}: {key} = "
                    f"{theirs.get(key)!r} there, {ours.get(key)!r} here; {RESTART_HINT}")
