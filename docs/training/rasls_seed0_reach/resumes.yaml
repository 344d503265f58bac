- time: '2026-12-21T04:54:13'
  checkpoint: 0000003840
  frames: 3840
  episodes: 230
  overrides:
    collector.total_frames: 12800
