- time: '2026-12-17T09:15:20'
  checkpoint: '0000021760'
  frames: 21760
  episodes: 502
  overrides:
    collector.total_frames: 21824
