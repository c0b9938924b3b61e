# foxglove_bridge (components/bridge, docs/bridge.md): Foxglove WebSocket server for the ground station.
# Use in a launch file: {type: foxglove_bridge, name: foxglove_bridge, params_file: params/bridge.yaml}
address: 127.0.0.1        # this host only (no authentication in the protocol); an interface's address or 0.0.0.0 serves the ground network
port: 8765                # Foxglove's default
ros_distro: jazzy         # serverInfo metadata ROS_DISTRO
topics: ['/flexstereo/.*', '/tf', '/tf_static', '/clock', '/diagnostics']   # whitelist (or topic_whitelist): ECMAScript regexes, whole ROS name must match
max_rate_hz:              # per client, first matching pattern wins; other topics at their publish rate
  '/flexstereo/stereo/.*': 2.0      # raw stereo pairs (2 x 720x480)
  '/flexstereo/depth/(image|disparity|points)': 5.0
  '/flexstereo/depth/preview/.*': 10.0
send_budget_bytes: 8388608   # per-client backlog above which frames >= large_frame_bytes are dropped
large_frame_bytes: 65536     # images, point clouds
send_limit_bytes: 33554432   # backlog above which every frame is dropped (bounds memory per client)
graph_poll_period_s: 0.5     # how often the discovered topic graph is checked for new / gone topics
# Locks (docs/bridge.md, "Acting on the aircraft"). Read-only by default. clientPublish lets Foxglove
# clients publish on the allowlisted topics only, services call the allowlisted ROS 2 services only,
# parameters show, set and follow (parametersSubscribe) the allowlisted live parameters only, and
# with any of them the bridge refuses to start without TLS and client authentication (a token and/or
# client certificates). connectionGraph is read only.
# tls: true
# certfile: /etc/flexstereo/bridge/cert.pem
# keyfile: /etc/flexstereo/bridge/key.pem
# client_ca_file: /etc/flexstereo/bridge/operators-ca.pem   # clients need a certificate this CA signed
# auth_token_file: /etc/flexstereo/bridge/token              # >= 16 characters; clients add ?token=... to the URL
# capabilities: [clientPublish, services, parameters, parametersSubscribe, connectionGraph]
# client_topic_whitelist: ['/flexstereo/operator/.*']
# service_whitelist: ['/flexstereo/filter/reset']
# param_whitelist: ['/flexstereo/depth\.matcher\..*', '/flexstereo/depth\.preview_.*']   # /node/name.parameter
# service_call_timeout_s: 5.0     # no reply by then: the client gets a serviceCallFailure (parameter requests too)
# parameter_poll_period_s: 1.0    # subscribed parameters (parametersSubscribe) are read this often; changes are sent
# client_message_rate_hz: 50     # per client, JSON requests and published messages together
# client_message_burst: 20
# max_client_message_bytes: 1048576
# max_pending_client_messages: 64   # queued for DDS; beyond it client messages are dropped (counted)
# client_publish_role: state
