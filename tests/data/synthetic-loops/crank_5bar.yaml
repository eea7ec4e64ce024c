closed_loop: [[closing_a, closing_b]]
type: [6d]
name_mot: [mot1, mot2]
