# Map C at 2 m only, 5 placements x 20 routings: C has ~930 guards per placement at 2 m, and the
# full 20 x 20 at this range alone takes about 50 minutes with 2 workers on the 2-core VM.
# Shares task files with full_C.yaml (same task ids), so both can write one results folder.
maps: [../../maps/C.yaml]
ranges_m: [2]
robots: [2, 3, 4]
methods: [rds, bp]
placements: 5
routings: 20
