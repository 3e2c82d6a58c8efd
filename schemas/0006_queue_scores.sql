-- Schema version 6: the apps' queue ordering figures, kept across launches and annotators, and
-- the import's quick check of unchanged samples.
-- hoi-align orders its queue by the human+object IoU of each sample's starting pose; computing
-- it means loading and rasterising every sample, so a background worker computes it once and
-- stores it here with its basis: a text naming everything the figure was computed from (the
-- sample's content hash, its object mesh version, the pose id and the mask versions; see
-- hoi::gui::SceneBasis). A figure whose basis no longer matches is recomputed. This is derived
-- data, not an annotation record: rows are replaced in place and write no audit row.
CREATE TABLE queue_scores (
  sample_id   INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  task        TEXT NOT NULL CHECK (length(task) > 0),   -- 'align'
  basis       TEXT NOT NULL,
  value       REAL NOT NULL,                            -- the figure; -1: the sample was unreadable
  computed_at TEXT NOT NULL,
  PRIMARY KEY (task, sample_id)
);

-- What the files of an imported sample looked like on disk: a hash of every file's path
-- relative to the sample folder, size and modification time (the files SampleHash covers, plus
-- the manifest entry). A re-import whose signature matches skips the sample by stat() alone,
-- before reading or hashing a byte; `hoi-store import --rehash` forces the full check. Derived
-- data like queue_scores: replaced in place, no audit row.
CREATE TABLE import_stat_signatures (
  sample_id   INTEGER PRIMARY KEY REFERENCES samples (id) ON DELETE CASCADE,
  signature   TEXT NOT NULL,
  recorded_at TEXT NOT NULL
);
