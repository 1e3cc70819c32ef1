# The paper's large-range regime (its second claim: BP about equal or slightly worse, RL 104-107 %
# at d = 400-500 cm on its map A): the project's maps A and B at 8, 10 and 12 m, where a few dozen
# guards suffice; 2-4 robots, both methods, 5 placements x 20 routings (a window of 2R + 1 = 321-481
# cells per guard makes each placement 10-40 s here: the 20 x 20 grid would take ~1.5 h on 2 cores),
# gridplan's defaults.
maps: [../../maps/A.yaml, ../../maps/B.yaml]
ranges_m: [8, 10, 12]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 5
routings: 20
