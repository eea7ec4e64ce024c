# The spherical 4-bar's cut revolute as two point constraints (../generate.py)
closed_loop:
  - [cut_1, cut_2]
  - [cut_1z, cut_2z]
type: [3d, 3d]
name_mot: [j1]
