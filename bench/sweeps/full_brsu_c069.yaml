# The issue's "whole sweep for one map" on one real map: brsu-c069 (a ROS scan), ranges 2-5 m, 2-4 robots,
# both methods, 20 placements x 20 routings (160 tasks, 9600 routing runs), gridplan's defaults of
# that time: no scan clean-up (the raw map; the tables of docs/experiments.md before the clean-up).
maps:
  - ../../../shared/maps/ros/brsu-c069/map.yaml
ranges_m: [2, 3, 4, 5]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 20
routings: 20
plan:
  map: {clean_m: 0, speck_m2: 0}
