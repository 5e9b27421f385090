"""Motion finishing (issue #16): the numpy twin of src/core/finish. `finish_motion` is the entry point."""

from .finish import finish_body, finish_motion, seam_frames, settle_frames, steps_of

__all__ = ["finish_body", "finish_motion", "seam_frames", "settle_frames", "steps_of"]
