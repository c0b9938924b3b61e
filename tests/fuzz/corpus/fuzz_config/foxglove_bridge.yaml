# The Foxglove WebSocket bridge alone, e.g. on the ground station (it bridges whatever it discovers on
# the domain) or next to the pipeline on board. docs/bridge.md
#   flexstereo launch bringup/foxglove_bridge.yaml        then Foxglove: ws://HOST:8765
qos: qos/flexstereo_qos.xml
namespace: /flexstereo
processes:
  - name: foxglove_bridge
    respawn: true
    components:
      - {type: foxglove_bridge, name: foxglove_bridge, params_file: params/bridge.yaml}
