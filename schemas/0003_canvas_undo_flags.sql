-- Schema version 3: mask versions on a canvas larger than the photo, undo of mask versions
-- and template assignments, and the alignment "cannot annotate" flag.

-- A mask version's pixel (0, 0) lies at image pixel (offset_x, offset_y); the canvas covers
-- the photo (checked by the store), so both offsets are <= 0.
ALTER TABLE mask_versions ADD COLUMN offset_x INTEGER NOT NULL DEFAULT 0 CHECK (offset_x <= 0);
ALTER TABLE mask_versions ADD COLUMN offset_y INTEGER NOT NULL DEFAULT 0 CHECK (offset_y <= 0);
ALTER TABLE mask_versions ADD COLUMN revoked_at TEXT;
ALTER TABLE mask_versions ADD COLUMN revoked_by INTEGER REFERENCES annotators (id);

ALTER TABLE template_assignments ADD COLUMN revoked_at TEXT;
ALTER TABLE template_assignments ADD COLUMN revoked_by INTEGER REFERENCES annotators (id);
CREATE INDEX template_assignments_sample ON template_assignments (sample_id, id);

-- Append-only like decisions: setting a new flag or clearing revokes the current one.
CREATE TABLE cannot_annotate (
  id           INTEGER PRIMARY KEY,
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  reason       TEXT NOT NULL CHECK (length(reason) > 0),
  annotator_id INTEGER NOT NULL REFERENCES annotators (id),
  created_at   TEXT NOT NULL,
  revoked_at   TEXT,
  revoked_by   INTEGER REFERENCES annotators (id)
);
CREATE INDEX cannot_annotate_sample ON cannot_annotate (sample_id, id);
