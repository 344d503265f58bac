- time: '2026-12-25T07:22:00'
  checkpoint: '0000010240'
  frames: 10240
  episodes: 489
  overrides: {}
