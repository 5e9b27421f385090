"""export/official/synthetic.py: its independent key table equals the replica's state dict."""

from __future__ import annotations

import pickle

import pytest
import torch

from export.official import synthetic
from export.official.replica import CVAE, OfficialConfig


def _replica_layout(cfg: dict) -> list[tuple[str, tuple]]:
    model = CVAE(OfficialConfig(**cfg))
    return [(k, tuple(v.shape)) for k, v in model.state_dict().items()]


@pytest.mark.parametrize("cfg", [synthetic.SMALL, synthetic.OFFICIAL], ids=["small", "official"])
def test_layout_matches_replica(cfg):
    table = synthetic.official_layout(**cfg)
    assert len({k for k, _ in table}) == len(table)
    assert sorted(table) == sorted(_replica_layout(cfg))


def test_official_size_counts():
    table = dict(synthetic.official_layout(**synthetic.OFFICIAL))
    assert len([k for k in table if k.startswith("encoder.encoder.layers.") and k.endswith("in_proj_weight")]) == 8
    assert len([k for k in table if k.startswith("decoder.decoder.layers.") and k.endswith("in_proj_weight")]) == 16
    assert table["decoder.pos_enc.pe"] == (119, 120, 512)
    assert table["priornet.pre_coder1.weight"] == (512, 4 * 159)  # axis-angle input: 52x3 + 3
    assert table["decoder.post_conv.weight"] == (315, 1, 5, 512)  # 6D output: 52x6 + 3
    assert table["postprocessor.layer.conv1.weight"] == (315, 1, 5, 315)
    assert table["priornet.bn.running_mean"] == (2048,)


def test_state_dict_is_prefixed_and_loads_strictly():
    sd = synthetic.random_state_dict(seed=1, **synthetic.SMALL)
    assert all(k.startswith("module.") for k in sd)
    model = CVAE(OfficialConfig(**synthetic.SMALL))
    model.load_state_dict({k[len("module."):]: v for k, v in sd.items()}, strict=True)
    assert sd["module.priornet.bn.num_batches_tracked"].dtype == torch.int64


def test_release_folder_structure(tmp_path):
    info = synthetic.write_release(tmp_path, 70, seed=2)
    assert (tmp_path / "data" / "datautils" / "babel_label.py").is_file()
    with open(tmp_path / "recursive" / "stats.pkl", "rb") as f:
        stats = pickle.load(f)
    assert len(info["used"]) == 53 and info["label"]["transition"] == 4
    assert sorted(info["label"].values()) == list(range(70))
    assert set(stats) == {info["label"][n] for n in info["used"]}
    assert all(set(v) == {"tr_len", "S2_len"} for v in stats.values())
