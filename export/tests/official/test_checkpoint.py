"""export/official/checkpoint.py: strict loading and a named error for each kind of bad file."""

from __future__ import annotations

import pytest
import torch

from export.official import checkpoint, synthetic
from export.official.replica import OfficialConfig

CFG = synthetic.SMALL


@pytest.fixture(scope="module")
def state():
    return synthetic.random_state_dict(seed=4, **CFG)


def _save(tmp_path, obj, name="last.pkl"):
    path = tmp_path / name
    torch.save(obj, path)
    return path


@pytest.mark.parametrize("prefix", ["module.", ""])
def test_loads_with_or_without_prefix(tmp_path, state, prefix):
    sd = {prefix + k[len("module."):]: v for k, v in state.items()}
    model, info = checkpoint.load_model(_save(tmp_path, sd), None, nhead=CFG["nhead"])
    assert info["config"] == OfficialConfig(**CFG)
    assert info["pe_max_abs_diff"] < 1e-4
    assert torch.equal(model.decoder.post_conv.weight, state["module.decoder.post_conv.weight"])


def test_expected_official_config_rejects_reduced_shapes(tmp_path, state):
    with pytest.raises(checkpoint.CheckpointError, match=r"wrong shapes: priornet.mean_actions.weight \(64, 32\)"):
        checkpoint.load_model(_save(tmp_path, state), OfficialConfig(num_labels=64), nhead=4)


def test_error_not_a_file(tmp_path):
    with pytest.raises(checkpoint.CheckpointError, match="is not a file"):
        checkpoint.load_model(tmp_path, None)


def test_error_not_loadable(tmp_path):
    path = tmp_path / "last.pkl"
    path.write_bytes(b"this is not a torch file")
    with pytest.raises(checkpoint.CheckpointError, match="is not a PyTorch checkpoint"):
        checkpoint.load_model(path, None)


def test_error_random_pickle_is_not_a_checkpoint(tmp_path):
    # torch's own message for this says "re-run with weights_only=False", which the CLI never offers
    import argparse
    import pickle
    path = tmp_path / "random.pkl"
    for protocol in (2, 4):
        path.write_bytes(pickle.dumps({"args": argparse.Namespace(lr=1e-4), "steps": [1, 2]}, protocol=protocol))
        with pytest.raises(checkpoint.CheckpointError, match="is not a PyTorch checkpoint") as e:
            checkpoint.load_model(path, None)
        assert "weights_only=False" not in str(e.value)


def test_error_not_a_state_dict(tmp_path):
    with pytest.raises(checkpoint.CheckpointError, match="holds a list, not a state dict"):
        checkpoint.load_model(_save(tmp_path, [torch.zeros(2)]), None)
    with pytest.raises(checkpoint.CheckpointError, match="not a state dict of tensors"):
        checkpoint.load_model(_save(tmp_path, {"module.a": 3}, "b.pkl"), None)


def test_error_missing_keys(tmp_path, state):
    sd = {k: v for k, v in state.items() if "postprocessor" not in k}
    with pytest.raises(checkpoint.CheckpointError, match="2 missing keys: postprocessor.layer.conv1.weight"):
        checkpoint.load_model(_save(tmp_path, sd), None, nhead=CFG["nhead"])


def test_error_unexpected_keys(tmp_path, state):
    sd = dict(state, **{"module.smplh_neutral_layer.v_template": torch.zeros(3)})
    with pytest.raises(checkpoint.CheckpointError, match="1 unexpected keys: smplh_neutral_layer.v_template"):
        checkpoint.load_model(_save(tmp_path, sd), None, nhead=CFG["nhead"])


def test_error_wrong_shape(tmp_path, state):
    sd = dict(state)
    sd["module.decoder.post_conv.bias"] = torch.zeros(312)
    with pytest.raises(checkpoint.CheckpointError, match=r"decoder.post_conv.bias \(312,\) \(expected \(315,\)\)"):
        checkpoint.load_model(_save(tmp_path, sd), None, nhead=CFG["nhead"])


def test_error_mixed_prefix(tmp_path, state):
    sd = dict(state)
    sd["decoder.extra"] = sd.pop("module.decoder.post_conv.bias")
    with pytest.raises(checkpoint.CheckpointError, match="mixes keys"):
        checkpoint.load_model(_save(tmp_path, sd), None, nhead=CFG["nhead"])


def test_error_positional_table_differs(tmp_path, state):
    sd = dict(state)
    sd["module.decoder.pos_enc.pe"] = sd["module.decoder.pos_enc.pe"] + 0.01
    with pytest.raises(checkpoint.CheckpointError, match="pos_enc.pe differs"):
        checkpoint.load_model(_save(tmp_path, sd), None, nhead=CFG["nhead"])
