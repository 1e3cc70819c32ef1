# A reduced version of real_offices.yaml that fits a 2-core machine in well under an hour:
# three real maps (willow-full-0.05 left out: ~2200 guards at 5 m), ranges 3 and 5 m, 2 and 4
# robots, 3 placements x 4 routings, the methods as published (no pruning, BP crumbs by the
# paper's rules, no scan clean-up) so that the paper's claims are tested on its own methods.
maps:
  - {path: ../../../shared/maps/ipa/office_a.png, resolution_m: 0.05}
  - {path: ../../../shared/maps/ipa/lab_ipa.png, resolution_m: 0.05}
  - ../../../shared/maps/ros/brsu-c069/map.yaml
ranges_m: [3, 5]
robots: [2, 4]
methods: [rds, bp]
placements: 3
routings: 4
plan:
  map: {clean_m: 0, speck_m2: 0}   # the raw map: no scan clean-up (ours)
  rds: {prune: false}
  bp: {prune: false, crumb_cells: 0}
