"""Kinematics: the tree on stacks of poses, the legs' closed forms, the closure at a pose
(:class:`gcasing.kinematics.assembly.Kinematics`) and on N poses (``batch``).

See docs/architecture.md.
"""
