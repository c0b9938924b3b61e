# Feature-poor frames: a lake of 250 m radius under the first 40 s of the track (the aircraft flies
# east along y = -139 m from x = -225 m), so for most of that time the near half of every image is
# still water (a dark body under the sky's reflection: almost no texture, and what there is moves
# with the view); land and villages remain beyond the far shore (docs/simulator.md).
scene: {lake_radius_m: 250, lake_center_m: [75, -139], lake_shore_m: 40}
