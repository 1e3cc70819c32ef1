# quick_real.yaml with gridplan's default placement options (redundant-guard pruning, BP's
# crumbs left to RDS steps) instead of the methods as published.
maps:
  - {path: ../../../shared/maps/ipa/office_a.png, resolution_m: 0.05}
  - {path: ../../../shared/maps/ipa/lab_ipa.png, resolution_m: 0.05}
  - ../../../shared/maps/ros/brsu-c069/map.yaml
ranges_m: [3, 5]
robots: [2, 4]
methods: [rds, bp]
placements: 3
routings: 4
