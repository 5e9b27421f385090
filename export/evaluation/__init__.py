"""The paper-style evaluation: the action recognizer, the metrics, the MultiAct rollout and its
baselines, the harness (evaluate.py, long_term.py, report.py), the ONNX variants' judge (variants.py)
and the joint-angle diagnostic."""
