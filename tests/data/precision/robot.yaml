# Each cut revolute of the double parallelogram as two point constraints (generate.py)
closed_loop:
  - [cut_b_1, cut_b_2]
  - [cut_b_1z, cut_b_2z]
  - [cut_c_1, cut_c_2]
  - [cut_c_1z, cut_c_2z]
type: [3d, 3d, 3d, 3d]
name_mot: [j_a]
