closed_loop: [[closing_a, closing_b]]
type: [3d]
name_mot: [mot_z, mot_x]
