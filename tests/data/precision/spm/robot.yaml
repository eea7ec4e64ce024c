# The spherical parallel manipulator's legs 2 and 3 end on a ball (../generate.py)
closed_loop:
  - [cut_2_1, cut_2_2]
  - [cut_3_1, cut_3_2]
type: [3d, 3d]
name_mot: [m1, m2, m3]
