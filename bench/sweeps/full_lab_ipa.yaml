# The issue's "whole sweep for one map" on one real map: lab_ipa, ranges 2-5 m, 2-4 robots,
# both methods, 20 placements x 20 routings (160 tasks, 9600 routing runs), gridplan's defaults of
# that time: no scan clean-up (the raw map; the tables of docs/experiments.md before the clean-up).
maps:
  - {path: ../../../shared/maps/ipa/lab_ipa.png, resolution_m: 0.05}
ranges_m: [2, 3, 4, 5]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 20
routings: 20
plan:
  map: {clean_m: 0, speck_m2: 0}
