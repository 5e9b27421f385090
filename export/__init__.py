"""MultiAct Web, Python side: builds what the page loads (body, corpus, models, ONNX, reports)."""
