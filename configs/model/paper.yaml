# The paper's network: 6 attention layers, 128 wide, 8 heads (rasls.models.PRESETS["paper"]).
preset: paper
