"""The model: robot, closed-loop, design and sweep files read into frozen data
(:class:`gcasing.model.robot.Robot`, :class:`gcasing.model.loops.LoopModel`).

See docs/architecture.md.
"""
