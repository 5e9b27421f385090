"""Bring your own MultiAct: a replica of the official MultiAct CVAE and its ONNX conversion (docs/official.md)."""
