# The paper's full grid on the project's map C alone: ranges 2-5 m, 2-4 robots, both methods,
# 20 placements x 20 routings (160 tasks, 9600 routing runs), gridplan's defaults.
maps: [../../maps/C.yaml]
ranges_m: [5, 4, 3, 2]   # the cheap ranges first: a run cut short still has whole ranges
robots: [2, 3, 4]
methods: [rds, bp]
placements: 20
routings: 20
