"""The training corpus: Bandai-Namco BVH archives -> takes of joined clips -> 20 fps -> our body
(retarget) -> action phases -> mirrored copies -> [S_p, T, S_c] windows (corpus.py builds it,
corpus_data.py reads it, corpus_report.py / corpus_render.py describe it)."""
