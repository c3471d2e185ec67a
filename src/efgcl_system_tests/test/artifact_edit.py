"""Rewrite the embedded metadata of a student file, TorchScript (.pt) or ONNX, for the refusal tests: the
contract's own edit_metadata (efgcl_interface.artifact), which driver_requirements also uses."""

from efgcl_interface.artifact import edit_metadata

__all__ = ["edit_metadata"]
