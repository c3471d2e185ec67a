"""Load and validate an exported student: TorchScript (.pt), torch.export (.pt2) or ONNX, with embedded metadata.

Needs only torch and numpy (onnxruntime for an ``.onnx`` file). The artifact
carries its interface (joint order, default pose, gains, scales, control
period, observation layout, history length) as the TorchScript extra file
``metadata.json``, or in an ONNX file as the ``metadata_props`` entry of the
same name; ``load_artifact`` refuses a file that is corrupt, lacks that
metadata, or disagrees with the robot description it is meant to drive.
A ``.pt2`` file is a ``torch.export`` program (torch 2.13 deprecates ``torch.jit``; this is its successor)
holding the same two files as extra files. Every format answers ``act(obs_history) -> numpy (N, joints)``.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Optional

import numpy as np
import torch

from .policy import PolicyInterface

METADATA_FILE = "metadata.json"
TRAINING_FILE = "training.json"


class ArtifactError(ValueError):
    """The policy file cannot be used; the message says why."""


ONNX_INPUT, ONNX_OUTPUT = "obs_history", "action"


@dataclass
class PolicyArtifact:
    module: Optional[torch.nn.Module]  # TorchScript, or a torch.export program's module; None for ONNX
    interface: PolicyInterface
    training: Dict
    path: str
    session: Any = None  # onnxruntime.InferenceSession for an .onnx file

    @property
    def format(self) -> str:
        if self.session is not None:
            return "onnx"
        return "torch.export" if self.path.endswith(".pt2") else "torchscript"

    def act(self, obs_history) -> np.ndarray:
        """Actions (N, joints) as float32 from stacked histories (N, obs_dim)."""
        x = np.ascontiguousarray(obs_history, dtype=np.float32)
        if self.session is not None:
            return self.session.run(None, {ONNX_INPUT: x})[0]
        with torch.inference_mode():
            return self.module(torch.from_numpy(x)).numpy()


def save_artifact(
    module: torch.nn.Module, interface: PolicyInterface, path: str, training: Optional[Dict] = None
) -> None:
    scripted = torch.jit.script(module.eval())
    files = {METADATA_FILE: interface.to_json(), TRAINING_FILE: json.dumps(training or {}, indent=2, default=str)}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    torch.jit.save(scripted, str(path), _extra_files=files)


def save_onnx_artifact(
    module: torch.nn.Module, interface: PolicyInterface, path: str, training: Optional[Dict] = None
) -> None:
    """The same student as ONNX (opset 18, batch dimension dynamic), its metadata in ``metadata_props``."""
    import onnx

    module = module.eval()
    example = torch.zeros(2, interface.obs_dim)
    batch = torch.export.Dim("batch", min=1, max=1 << 16)
    program = torch.onnx.export(
        module,
        (example,),
        input_names=[ONNX_INPUT],
        output_names=[ONNX_OUTPUT],
        dynamic_shapes=({0: batch},),
        dynamo=True,
        verbose=False,
    )
    model = program.model_proto
    for key, value in ((METADATA_FILE, interface.to_json()), (TRAINING_FILE, json.dumps(training or {}, default=str))):
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))


def save_export_artifact(
    module: torch.nn.Module, interface: PolicyInterface, path: str, training: Optional[Dict] = None
) -> None:
    """The same student as a torch.export program (.pt2, batch dimension dynamic), its metadata as extra files."""
    module = module.eval()
    batch = torch.export.Dim("batch", min=1, max=1 << 16)
    program = torch.export.export(module, (torch.zeros(2, interface.obs_dim),), dynamic_shapes=({0: batch},))
    files = {METADATA_FILE: interface.to_json(), TRAINING_FILE: json.dumps(training or {}, indent=2, default=str)}
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    torch.export.save(program, str(path), extra_files=files)


def _load_exported(p: Path):
    """(module, metadata text, training text) of a torch.export student."""
    files = {METADATA_FILE: "", TRAINING_FILE: ""}
    try:
        program = torch.export.load(str(p), extra_files=files)
    except Exception as exc:  # a bad zip, a truncated archive, a foreign file
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArtifactError(
            f"policy file {p} is not a readable torch.export program (corrupt or truncated?): {first[:200]}"
        ) from None
    return program.module(), files[METADATA_FILE], files[TRAINING_FILE]


def _load_onnx(p: Path):
    """(session, metadata text, training text) of an ONNX student."""
    import onnxruntime

    options = onnxruntime.SessionOptions()
    # one thread each, as for TorchScript in the node: beside a driver on the same cores more threads cost
    options.intra_op_num_threads = options.inter_op_num_threads = 1
    options.execution_mode = onnxruntime.ExecutionMode.ORT_SEQUENTIAL
    options.log_severity_level = 3
    try:
        session = onnxruntime.InferenceSession(str(p), options, providers=["CPUExecutionProvider"])
    except Exception as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArtifactError(f"policy file {p} is not a readable ONNX model (corrupt or truncated?): {first}") from None
    props = session.get_modelmeta().custom_metadata_map
    names = [i.name for i in session.get_inputs()]
    if names != [ONNX_INPUT]:
        raise ArtifactError(f"policy file {p} takes inputs {names}, expected [{ONNX_INPUT!r}]")
    return session, props.get(METADATA_FILE, ""), props.get(TRAINING_FILE, "")


def load_artifact(path: str, robot_description: Optional[Dict] = None) -> PolicyArtifact:
    p = Path(path)
    if not p.is_file():
        raise ArtifactError(f"policy file {p} does not exist")
    if p.suffix == ".onnx":
        session, metadata, training = _load_onnx(p)
        return _checked(PolicyArtifact(None, None, {}, str(p), session), metadata, training, robot_description)
    if p.suffix == ".pt2":
        module, metadata, training = _load_exported(p)
        return _checked(PolicyArtifact(module, None, {}, str(p)), metadata, training, robot_description)
    files = {METADATA_FILE: "", TRAINING_FILE: ""}
    try:
        module = torch.jit.load(str(p), map_location="cpu", _extra_files=files)
    except Exception as exc:  # torch raises RuntimeError/ValueError on bad zips
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ArtifactError(
            f"policy file {p} is not a readable TorchScript archive (corrupt or truncated?): {first}"
        ) from None
    module.eval()
    artifact = PolicyArtifact(module=module, interface=None, training={}, path=str(p))
    return _checked(artifact, files[METADATA_FILE], files[TRAINING_FILE], robot_description)


def _checked(artifact: PolicyArtifact, metadata: str, training: str, robot_description) -> PolicyArtifact:
    """Parse and check the metadata against the robot, then the model against its declared shapes."""
    p = artifact.path
    if not metadata:
        raise ArtifactError(f"policy file {p} has no embedded {METADATA_FILE}: export it with efgcl_train's exporter")
    try:
        interface = PolicyInterface.from_json(metadata)
    except ValueError as exc:
        raise ArtifactError(f"policy file {p}: {exc}") from None
    if robot_description is not None:
        problems = interface.mismatches(robot_description)
        if problems:
            raise ArtifactError(f"policy file {p} does not match the robot description: " + "; ".join(problems))
    artifact.interface = interface
    try:
        # a few calls also warm TorchScript's profiling executor (and onnxruntime's allocator), so the
        # first control ticks are not the slow ones
        for _ in range(3):
            out = artifact.act(np.zeros((1, interface.obs_dim), np.float32))
    except Exception as exc:  # TorchScript errors are long tracebacks: keep the line that says what is wrong
        lines = [x.strip() for x in str(exc).splitlines() if x.strip()]
        why = next(
            (x for x in reversed(lines) if "Error" in x or "shape" in x), lines[-1] if lines else type(exc).__name__
        )
        raise ArtifactError(
            f"policy file {p} does not accept its declared input of {interface.obs_dim} values "
            f"(history {interface.history_length} x {interface.obs_dim // interface.history_length}): "
            f"{why[:300]}"
        ) from None
    if tuple(out.shape) != (1, interface.num_joints):
        raise ArtifactError(f"policy file {p} outputs shape {tuple(out.shape)}, expected (1, {interface.num_joints})")
    artifact.training = json.loads(training) if training else {}
    return artifact


def edit_metadata(src: Path, dst: Path, edit: Callable[[dict], Optional[dict]]) -> Path:
    """Copy src to dst with metadata.json replaced by edit(metadata) (edit returning None removes it), every other
    entry byte for byte: the weights and the training record are not touched. TorchScript or ONNX."""
    if str(src).endswith(".onnx"):
        import onnx

        model = onnx.load(str(src))
        props = {p.key: p.value for p in model.metadata_props}
        new = edit(json.loads(props[METADATA_FILE]))
        del model.metadata_props[:]
        for key, value in props.items():
            if key == METADATA_FILE:
                if new is None:
                    continue
                value = json.dumps(new)
            entry = model.metadata_props.add()
            entry.key, entry.value = key, value
        onnx.save(model, str(dst))
        return dst
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.endswith("extra/" + METADATA_FILE):
                new = edit(json.loads(data))
                if new is None:
                    continue
                data = json.dumps(new).encode()
            zout.writestr(item, data)
    return dst
