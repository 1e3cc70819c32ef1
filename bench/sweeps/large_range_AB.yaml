# The paper's large-range regime (its second claim: BP about equal or slightly worse, RL 104-107 %
# at d = 400-500 cm on its map A): the project's maps A and B at 8, 10 and 12 m, where a few dozen
# guards suffice; 2-4 robots, both methods, 20 placements x 20 routings, gridplan's defaults (with
# the numba placement kernels a placement takes a few seconds here; 10-40 s in JAX, when this grid
# ran at 5 placements).
maps: [../../maps/A.yaml, ../../maps/B.yaml]
ranges_m: [8, 10, 12]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 20
routings: 20
