"""What a run leaves: CSV traces and their publication (``recording``), the sidecar of what produced them
(``provenance``), plots (``plotting``), the animation (``animation``) and the one-paragraph summary (``summary``)."""
