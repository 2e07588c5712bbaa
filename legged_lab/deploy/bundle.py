"""The deployable policy bundle: what a robot (or another simulator) needs to run a trained policy.

A bundle is a folder of three files:
- ``policy.onnx``: the actor, observation normalizer included (the input is the raw observation vector),
  deterministic output, a dynamic batch dimension, weights inside the file, the contract in its metadata;
- ``policy.json``: the contract: joints in action order with default positions, gains and limits, the control
  law (type, action scale and clipping, control and physics rates), the observation terms in order with their
  sizes, scales, slices, meaning and the reference (``module:qualname``, and the module's file) by which plain
  MuJoCo imports each term's plain-MuJoCo definition, the clipping, the command ranges;
- ``robot.xml``: the task's scene as MJCF with the ``home`` keyframe (``deploy.scene``), the torque motors that
  the contract's PD law drives.

``export_bundle`` writes one from a built env and its policy; ``load_bundle`` reads one back (sim2sim runs
from nothing else).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import logging
import warnings
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import torch

from legged_lab.actuators import control_law
from legged_lab.deploy.layout import observation_layout
from legged_lab.deploy.scene import KEYFRAME, write_scene
from legged_lab.terms.declare import plain_mujoco_missing, reference, source_file
from legged_lab.utils.errors import UserError

FORMAT = "legged_lab.policy_bundle/1"
POLICY_FILE, CONTRACT_FILE, SCENE_FILE = "policy.onnx", "policy.json", "robot.xml"
COMMAND_NAMES = ("lin_vel_x", "lin_vel_y", "ang_vel_yaw")


class BundleError(UserError, ValueError):
    """A bundle folder is missing, incomplete or of another format."""


class ExportError(UserError, ValueError):
    """The env's policy cannot be exported: an observation term has no plain-MuJoCo definition."""


def _numbers(values) -> list:
    """A JSON list of the env's float32 values, each written in its shortest form that reads back as the same
    float32 (0.4, not 0.4000000059604645); non-finite values (an unlimited joint) become null."""
    return [float(str(v)) if np.isfinite(v) else None for v in np.asarray(values, dtype=np.float32).ravel()]


def build_contract(env, task: str, checkpoint: Path | None = None) -> dict:
    """The contract of ``env``'s policy (see the module docstring); ExportError when a policy observation term
    has no plain-MuJoCo definition."""
    cfg = env.cfg
    f = lambda t: t.detach().cpu().numpy()  # noqa: E731
    layout = observation_layout(env, "policy")
    terms, start = [], 0
    for term in layout:
        missing = plain_mujoco_missing(term.term)
        if missing:
            raise ExportError(missing)
        terms.append({"name": term.name, "size": term.size, "slice": [start, start + term.size],
                      "scale": term.scale_for_json(), "description": term.term.description or "(no description)",
                      "term": reference(term.term), "file": source_file(term.term)})
        start += term.size
    observations = {"dim": start, "clip": float(cfg.normalization.clip_observations), "terms": terms}
    if any(t.name == "height_scan" for t in layout):
        observations["height_scan_points"] = f(env.height_points).astype(np.float64).tolist()
    num_commands = min(int(cfg.commands.num_commands), 3)
    ranges = cfg.commands.ranges
    commands = {"names": list(COMMAND_NAMES[:num_commands]),
                "ranges": {n: [float(v) for v in getattr(ranges, n)] for n in COMMAND_NAMES[:num_commands]}}
    control_type = cfg.control.control_type
    body_names = env.robot.body_names
    return {
        "format": FORMAT,
        "task": task,
        "checkpoint": str(checkpoint) if checkpoint else None,
        "exported": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "policy": {"file": POLICY_FILE, "input": "obs", "output": "actions", "obs_dim": start,
                   "action_dim": int(env.num_actions),
                   "normalizer": "inside the graph: the input is the raw (scaled, clipped) observation"},
        "scene": {"file": SCENE_FILE, "keyframe": KEYFRAME, "floating_base": bool(env.floating_base),
                  "root_body": body_names[1], "ground_geom": "floor",
                  "heightfield": bool(env.heightfield)},
        "joints": {
            "names": list(env.dof_names),
            "default_pos": _numbers(f(env.default_dof_pos)),
            "stiffness": _numbers(f(env.p_gains)),
            "damping": _numbers(f(env.d_gains)),
            "torque_limit": _numbers(f(env.torque_limits)),
            "velocity_limit": _numbers(f(env.dof_vel_limits)),
        },
        "control": {
            "type": control_type,
            "law": control_law.describe(control_type),
            "symbols": control_law.symbols(control_type),
            "action_scale": float(cfg.control.action_scale),
            "clip_actions": float(cfg.normalization.clip_actions),
            "dt": float(env.dt),
            "physics_dt": float(cfg.sim.dt),
            "decimation": int(cfg.control.decimation),
            "note": "a and target once per control step, tau once per physics step (decimation physics steps "
                    "per control step)",
        },
        "observations": observations,
        "commands": commands,
        "termination": {"contact_bodies": [body_names[i] for i in f(env.termination_contact_indices).tolist()],
                        "contact_force": 1.0},
    }


def export_onnx(policy, obs_dim: int, path: Path, metadata: dict) -> Path:
    """Write rsl-rl's actor ``policy`` (an MLPModel) as a self-contained ONNX file: normalizer and deterministic
    output inside, input ``obs`` (batch, obs_dim), output ``actions`` (batch, actions), batch dynamic;
    ``metadata`` (key -> JSON-able value) goes into the model's metadata_props."""
    import onnx

    module = copy.deepcopy(policy.as_jit()).cpu().eval()
    path.parent.mkdir(parents=True, exist_ok=True)
    registration = logging.getLogger("torch.onnx._internal.exporter._registration")
    level = registration.level
    registration.setLevel(logging.ERROR)  # "torchvision is not installed": nothing an MLP needs
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(module, (torch.zeros(1, obs_dim),), str(path), input_names=["obs"],
                              output_names=["actions"], opset_version=18, dynamo=True, external_data=False,
                              dynamic_shapes=({0: torch.export.Dim("batch")},), verbose=False)
    finally:
        registration.setLevel(level)
    model = onnx.load(str(path))
    for key, value in metadata.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value if isinstance(value, str) else json.dumps(value)
    model.producer_name = "legged_lab"
    onnx.save(model, str(path))
    return path


def export_bundle(env, policy, out_dir: str | Path, task: str, checkpoint: Path | None = None) -> Path:
    """Write the bundle of ``env``'s task and ``policy`` into ``out_dir`` (see the module docstring)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    contract = build_contract(env, task, checkpoint)
    write_scene(env, out_dir / SCENE_FILE)
    metadata = {key: contract[key] for key in ("format", "task", "checkpoint", "joints", "control",
                                               "observations", "commands")}
    export_onnx(policy, contract["policy"]["obs_dim"], out_dir / POLICY_FILE, metadata)
    (out_dir / CONTRACT_FILE).write_text(json.dumps(contract, indent=2))
    return out_dir


@dataclasses.dataclass
class Bundle:
    folder: Path
    contract: dict

    @property
    def policy_path(self) -> Path:
        return self.folder / self.contract["policy"]["file"]

    @property
    def scene_path(self) -> Path:
        return self.folder / self.contract["scene"]["file"]


def load_bundle(folder: str | Path) -> Bundle:
    """Read a bundle folder's contract; BundleError when a file is missing or the format is another."""
    folder = Path(folder)
    contract_path = folder / CONTRACT_FILE
    if not contract_path.is_file():
        raise BundleError(f"no policy bundle in {folder} ({CONTRACT_FILE} missing): play.py or sim2sim.py "
                          "exports one into the run's exported/ folder")
    contract = json.loads(contract_path.read_text())
    if contract.get("format") != FORMAT:
        raise BundleError(f"{contract_path} is of format {contract.get('format')!r}, not {FORMAT!r}: export it again")
    bundle = Bundle(folder, contract)
    for path in (bundle.policy_path, bundle.scene_path):
        if not path.is_file():
            raise BundleError(f"the bundle in {folder} lacks {path.name}: export it again")
    return bundle
