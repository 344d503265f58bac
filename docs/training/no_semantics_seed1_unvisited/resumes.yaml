- time: '2026-12-25T04:24:26'
  checkpoint: '0000005120'
  frames: 5120
  episodes: 403
  overrides: {}
