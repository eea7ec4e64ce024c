"""The edges of the flow: files read safely (inputs, yaml_reader, poses) and results
written (rows, csvtext, sections, parquet, report, plots, loop_report, outputs).

See docs/architecture.md.
"""
