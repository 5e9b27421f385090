"""ONNX: the contract export of MACVAE and ACTOR, its exact fast form, graph variants, the model
bundle (manifest.json), the cross-language test vectors, FLOP counts and the Python bench."""
