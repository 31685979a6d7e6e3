admittance:
  rate_hz: 100
  mass_kg: [2.4, 2.4, 2.4]
world:
  boxes:
    - {center_m: [1, 0, 1], size_m: [1, 1, 2]}
drone:
  start_m: [0, 0, 0.8]
person:
  script:
    - {wait_s: 1}
    - {drag_by_m: [1, 0, 0], duration_s: 2}
