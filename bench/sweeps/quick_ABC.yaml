# A reduced version of paper_ABC.yaml that fits a 2-core machine in well under an hour:
# ranges 3 and 5 m, 2 and 4 robots, 3 placements x 4 routings.
maps: [../../maps/A.yaml, ../../maps/B.yaml, ../../maps/C.yaml]
ranges_m: [3, 5]
robots: [2, 4]
methods: [rds, bp]
placements: 3
routings: 4
