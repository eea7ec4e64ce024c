# A singularity gate for the 3-UPU: every pose of this box must be regular with
# sigma_min/sigma_max at least 0.05. Run: gcasing gate docs/examples/gate.yaml --root .
robot: ../../robots/3-upu.yaml
workspace:
  x: [-0.05, 0.05, 3]
  y: [-0.05, 0.05, 3]
  z: [0.30, 0.40, 3]
margin: 0.05
measure: sigma_ratio
