"""Files at the edge: trajectory CSV, per-pose records, summary JSON, atomic writes."""
