# The paper's experiment (Tables 1-4) on the project's maps A, B, C: ranges 2-5 m (the
# paper's 200-500 read as centimetres), 2-4 robots, RDS (k = 50) and BP (the paper's d_b,
# here min(d/2, 2 m)), 20 placements x 20 routings.
#   gridplan sweep bench/sweeps/paper_ABC.yaml && gridplan report gridplan-sweeps/paper_ABC
maps: [../../maps/A.yaml, ../../maps/B.yaml, ../../maps/C.yaml]
ranges_m: [2, 3, 4, 5]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 20
routings: 20
