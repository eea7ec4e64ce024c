# A design sweep of Tsai's 3-UPU: base radius a against platform radius b, every design
# gated over the radial segment 0 <= x <= 0.3 (y = 0, z = 0.35). The constraint-singular
# cylinder has radius 2|a - b| (tests/oracles.py), so the safe designs are those with
# 2|a - b| > 0.3 (plus a band of about 0.01 that the margin adds): the line a - b = 0.15.
# Run: gcasing sweep docs/examples/3-upu-sweep.yaml --root . --out designs.csv --plot designs.png
# robots/3-upu.yaml is parametric (docs/parameters.md): its parameters a, b (and h) are
# set for each design.
robot: ../../robots/3-upu.yaml
parameters:            # a grid of designs: name -> [start, stop, count]
  a: [0.20, 0.40, 5]
  b: [0.05, 0.25, 5]
workspace:             # as a gate's: task coordinate -> [start, stop, count]
  x: [0.0, 0.3, 31]
margin: 0.004
measure: sigma_ratio
