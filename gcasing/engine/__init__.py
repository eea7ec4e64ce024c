"""The engine: scans (the batch, its plan, the compiled verdict), sweeps, closed-loop
scans, and what the commands run.

See docs/architecture.md.
"""
