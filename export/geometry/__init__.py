"""Geometry shared by every stage: rotations, the 315-d frame, the SMPL-H skeleton, forward kinematics
and skinning, face-front canonicalization. Imports nothing else of export/."""
