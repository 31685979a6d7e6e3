# The Foxglove bridge (services/foxglove_bridge): Foxglove's WebSocket protocol for the live pipeline.
# Every key is optional; shown are the defaults. In Foxglove: Open connection, Foxglove WebSocket,
# ws://<host>:8765.
dds:
  domain_id: 0
  namespace: /mri
log:
  level: info
foxglove_bridge:
  bind_address: 127.0.0.1         # 0.0.0.0 to serve Foxglove on another machine
  port: 8765                      # Foxglove's default; 0: any free port (logged)
  max_frame_bytes: 16777216       # a client's frames are read up to this size
  max_queue: 256                  # per client outgoing frames; a slow client loses its own oldest
  max_queue_bytes: 67108864       # per client outgoing bytes, the same rule
  time_rate_hz: 10                # the server's time, for Foxglove's timeline
  client_publish_topics: [planning/goal, control/mode, map/command]   # what a client may publish (clientPublish)
