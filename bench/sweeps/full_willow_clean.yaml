# The full grid on willow-full-0.05 (the largest scan, 58 x 80 m): ranges 2-5 m, 2-4 robots, both
# methods, 20 placements x 20 routings (160 tasks), gridplan's defaults with the scan clean-up.
maps:
  - {path: ../../../shared/maps/ros/willow-full-0.05.pgm, resolution_m: 0.05}
ranges_m: [5, 4, 3, 2]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 20
routings: 20
