# The same grid on real office and lab maps from ../shared/maps (0.05 m/px, default start).
maps:
  - {path: ../../../shared/maps/ros/willow-full-0.05.pgm, resolution_m: 0.05}
  - {path: ../../../shared/maps/ipa/office_a.png, resolution_m: 0.05}
  - {path: ../../../shared/maps/ipa/lab_ipa.png, resolution_m: 0.05}
  - ../../../shared/maps/ros/brsu-c069/map.yaml
ranges_m: [2, 3, 4, 5]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 20
routings: 20
