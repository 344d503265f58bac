"""Names of the files in a run folder of ``rasls.train`` (read by resume and the report)."""

CONFIG_FILE = "config.yaml"
"""The run's resolved config (written by ``rasls.train``, read on resume and by the report)."""
HISTORY_FILE = "history.json"
"""The run's logs: per batch, per evaluation, per training episode."""
POLICY_FILE = "policy.pt"
"""The trained actor (:func:`rasls.models.load_policy`)."""
