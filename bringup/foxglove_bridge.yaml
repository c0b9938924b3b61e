# The Foxglove WebSocket bridge alone, e.g. on the ground station (it bridges whatever it discovers on
# the domain) or next to the pipeline on board. docs/bridge.md
#   flexstereo launch bringup/foxglove_bridge.yaml        then Foxglove: ws://HOST:8765
#     [--arg use_sim_time=true]   replays: Foxglove follows /clock (the bridge's `time` capability)
qos: qos/flexstereo_qos.xml
use_sim_time: ${use_sim_time:-false}
namespace: /flexstereo
processes:
  - name: foxglove_bridge
    respawn: true
    components:
      - {type: foxglove_bridge, name: foxglove_bridge, params_file: params/bridge.yaml}
