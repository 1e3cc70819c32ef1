# willow-full-0.05 with the clean-up on a reduced grid that fits a shared 2-core machine: ranges 5 and
# 3 m, 2-4 robots, both methods, 5 placements x 10 routings (20 tasks, 600 routing runs); the full
# grid (full_willow_clean.yaml) needs ~160 placements of 700-1500 guards.
maps:
  - {path: ../../../shared/maps/ros/willow-full-0.05.pgm, resolution_m: 0.05}
ranges_m: [5, 3]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 5
routings: 10
