# A URDF leg posed at a configuration that does not reach the attachment it states, for the
# errors of docs/robot-format.md: at the zero configuration the tip of urdf/chain.urdf is at
# (0, 0.02, 0.4); j3 (prismatic, along z) at 0.05 puts it 0.05 m above the attachment.
gcasing: 1
name: broken example
source: tests
units: m
task: [x, y, z, rx, ry, rz]
legs:
  - name: leg1
    attachment: [0, 0.02, 0.4]
    urdf:
      file: urdf/chain.urdf
      base_link: base
      tip_link: tip
      configuration: {j3: 0.05}
