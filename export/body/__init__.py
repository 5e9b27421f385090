"""The open default body: building public/models/body.bin from the CC0 MakeHuman assets (build.py),
the body.bin reader and writer (asset.py), and a small matplotlib renderer for its report (render.py)."""
