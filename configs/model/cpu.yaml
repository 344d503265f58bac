# The attention encoder-decoder sized for 2-core machines (rasls.models.PRESETS["cpu"]).
preset: cpu
