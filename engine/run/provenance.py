"""Where a run's initial state comes from, and what determines its result
(``RunIdentity``: the scene, the specification and the initial state, and
their hash, which its checkpoints record and check).

Starting from another run (``init_from``): the final positions, orientations
and Lees–Edwards offset of the earlier run are kept, and its velocities are
rescaled to the new shear rate: ``v = s (v_old - gammadot_old y x) +
gammadot y x`` and ``w = s w_old`` with ``s = gammadot / gammadot_old``
(steady-state velocities of a quasistatic flow are proportional to the shear
rate; ``s = 1`` keeps them exactly). ``N``, ``alpha`` and ``phi`` must match.
The provenance (file, its SHA-256, its shear rate, code version and end
strain) is recorded in the run file.
"""
import dataclasses
import hashlib
import json
import math
from pathlib import Path

import numpy as np

from .. import checkpoint as ckpt
from .. import output
from .spec import RunError

def _json_round_trip(document):
    return json.loads(json.dumps(document))


def _file_sha256(path):
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def initial_from_file(scene, path):
    """State and provenance for a run of ``scene`` started from the final
    configuration of the run file ``path`` (module docstring)."""
    attrs, state = output.read_final_state(path)
    for name in ("N", "alpha", "phi"):
        theirs = attrs.get(name)
        ours = getattr(scene, name)
        try:
            same = theirs is not None and float(theirs) == float(ours)
        except (TypeError, ValueError):
            same = False
        if not same:
            raise RunError(f"--init-from {path}: its {name} = {theirs} differs from "
                           f"this scene's {name} = {ours} (N, alpha and phi must match)")
    expected = {"pos": (scene.N, 3), "vel": (scene.N, 3), "omega": (scene.N, 3),
                "quat": (scene.N, 4)}
    for name, shape in expected.items():
        if state[name].shape != shape:
            raise RunError(f"--init-from {path}: final_{name} has shape "
                           f"{state[name].shape}, expected {shape}")
    try:
        old_rate = float(attrs.get("gammadot", scene.gammadot))
    except (TypeError, ValueError):
        old_rate = math.nan
    if not (0.0 <= old_rate < math.inf):
        raise RunError(f"--init-from {path}: its gammadot = {attrs.get('gammadot')!r} "
                       f"is not a shear rate")
    scale = scene.gammadot / old_rate if old_rate > 0 else 1.0
    vel = state["vel"]
    omega = state["omega"]
    if scale != 1.0:
        y = state["pos"][:, 1]
        vel = vel.copy()
        vel[:, 0] -= old_rate * y
        vel *= scale
        vel[:, 0] += scene.gammadot * y
        omega = omega * scale
    new_state = {"pos": state["pos"], "vel": vel, "omega": omega, "quat": state["quat"],
                 "offset": state["offset"], "step": 0, "strain_start": state["strain"]}
    if not scene.is_sphere and not np.any(state["quat"]):
        raise RunError(f"--init-from {path}: it holds no orientations (a sphere run?)")
    sha = _file_sha256(path)
    provenance = {"init_from": str(Path(path).resolve()), "init_from_sha256": sha,
                  "init_from_gammadot": old_rate,
                  "init_from_end_strain": state["strain"],
                  "init_from_code_version": str(attrs.get("code_version", "")),
                  "init_velocity_scale": scale}
    return new_state, {"kind": "file", "sha256": sha}, provenance


@dataclasses.dataclass(frozen=True)
class RunIdentity:
    """What determines a run's result, as its checkpoints record and check
    it: the scene, the specification and where the initial state came from
    (``init``; JSON-able dicts), their SHA-256 ``hash``, and the provenance
    the output carries."""

    scene: dict
    spec: dict
    init: dict
    provenance: dict
    hash: str


def run_identity(scene, spec, init_from, initial_state):
    """``(RunIdentity, initial state dict or None for a fresh start)``."""
    scene_dict = _json_round_trip(scene.as_dict())
    spec_dict = _json_round_trip(spec.identity())
    if init_from is not None and initial_state is not None:
        raise RunError("run: give init_from or initial_state, not both")
    if init_from is not None:
        init_state, init_dict, provenance = initial_from_file(scene, init_from)
    elif initial_state is not None:
        init_state = dict(initial_state)
        sha = ckpt.identity_hash({name: hashlib.sha256(
            np.ascontiguousarray(np.asarray(value, dtype=np.float64)).tobytes()
        ).hexdigest() for name, value in init_state.items()})
        init_dict = {"kind": "state", "sha256": sha}
        provenance = {"init_from": "", "initial_state_sha256": sha}
    else:
        init_state, init_dict, provenance = None, {"kind": "fresh"}, {"init_from": ""}
    digest = ckpt.identity_hash({"scene": scene_dict, "spec": spec_dict,
                                 "init": init_dict})
    return RunIdentity(scene_dict, spec_dict, init_dict, provenance, digest), init_state
