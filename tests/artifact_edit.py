"""Rewrite the embedded metadata of a student file, TorchScript (.pt) or ONNX, for the refusal tests."""

import json
import zipfile
from pathlib import Path
from typing import Callable, Optional

METADATA = "metadata.json"


def edit_metadata(src: Path, dst: Path, edit: Callable[[dict], Optional[dict]]) -> Path:
    """Copy src to dst with metadata.json replaced by edit(metadata); edit returning None removes it."""
    if str(src).endswith(".onnx"):
        import onnx

        model = onnx.load(str(src))
        props = {p.key: p.value for p in model.metadata_props}
        new = edit(json.loads(props[METADATA]))
        del model.metadata_props[:]
        for key, value in props.items():
            if key == METADATA:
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
            if item.filename.endswith("extra/" + METADATA):
                new = edit(json.loads(data))
                if new is None:
                    continue
                data = json.dumps(new).encode()
            zout.writestr(item, data)
    return dst
