# A two-floor building (gridplan.building): map B on the ground floor, map C above it.
# Plan it with: gridplan plan maps/building.yaml --speed 0.5 --dwell 5 --robots 4
floors:
  - {name: ground, map: B.yaml}            # paths relative to this file
  - {name: first, map: C.yaml, resolution_m: 0.05}
connectors:                                # time_s: seconds per floor travelled
  - {name: lift1, kind: lift, time_s: 40, at: {ground: [10.0, 10.0], first: [10.0, 10.0]}}
  - {name: stairs, kind: stairs, time_s: 60, at: {ground: [50.0, 3.0], first: [50.0, 3.0]}}
start: {floor: ground, xy: [8.0, 8.0]}     # or starts: [{floor: ..., xy: [...]}, ...], one per robot
