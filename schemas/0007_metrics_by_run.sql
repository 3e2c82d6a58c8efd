-- Schema version 7: metric values keyed as they are written and read. A run records all its
-- values at once and they are read back by run (AnnotationStore::Metrics), so the primary key
-- (run_id, sample_id, method, metric) is the table itself (WITHOUT ROWID: one B-tree instead
-- of a rowid table plus its key index), and the per-sample index metrics_sample, which every
-- insert had to update at a place far from the previous one, is gone (samples are never
-- deleted; a delete would still cascade, by a scan). Measured by bench_eval_end_phase.

CREATE TABLE metrics_v7 (
  run_id    TEXT NOT NULL REFERENCES runs (id),
  sample_id INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  method    TEXT NOT NULL,
  metric    TEXT NOT NULL,
  value     REAL NOT NULL,
  PRIMARY KEY (run_id, sample_id, method, metric)
) WITHOUT ROWID;
INSERT INTO metrics_v7 (run_id, sample_id, method, metric, value)
  SELECT run_id, sample_id, method, metric, value FROM metrics;
DROP TABLE metrics;
ALTER TABLE metrics_v7 RENAME TO metrics;
