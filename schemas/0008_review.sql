-- Schema version 8: working as a team. Reviews of finished samples, and which annotator is
-- to annotate which sample (hoi-store assign; a sample given to two annotators is annotated
-- twice, independently, for hoi-store agreement). A write over another annotator's result that
-- the annotator confirmed is recorded in the audit log ("confirm_overwrite"), not here.

-- A reviewer's verdict on one annotator's result of a task. result_ref names the records
-- reviewed (hoi::store::ResultRef: e.g. "pose:12" for align, "human:3,object:4,contacts:7,
-- mask:2" for filter); when the sample's result changes afterwards (the annotator re-did a
-- rejected sample) the review no longer applies and the sample awaits review again.
-- Append-only; an undo sets revoked_*.
CREATE TABLE reviews (
  id           INTEGER PRIMARY KEY,
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  task         TEXT NOT NULL CHECK (task IN ('filter', 'align')),
  verdict      TEXT NOT NULL CHECK (verdict IN ('approved', 'rejected')),
  reason       TEXT NOT NULL,                      -- empty only for an approval
  result_ref   TEXT NOT NULL CHECK (length(result_ref) > 0),
  annotator_id INTEGER REFERENCES annotators (id), -- whose result was reviewed (latest author)
  reviewer_id  INTEGER NOT NULL REFERENCES annotators (id),
  created_at   TEXT NOT NULL,
  revoked_at   TEXT,
  revoked_by   INTEGER REFERENCES annotators (id),
  CHECK (verdict = 'approved' OR length(reason) > 0)
);
CREATE INDEX reviews_sample ON reviews (sample_id, task, id);

-- Work assignments: an annotator's queues list only the samples assigned to them (when they
-- have any). batch names the assign call (its seed and overlap), for the audit trail.
CREATE TABLE assignments (
  sample_id    INTEGER NOT NULL REFERENCES samples (id) ON DELETE CASCADE,
  annotator_id INTEGER NOT NULL REFERENCES annotators (id),
  batch        TEXT NOT NULL,
  created_at   TEXT NOT NULL,
  PRIMARY KEY (sample_id, annotator_id)
);
CREATE INDEX assignments_annotator ON assignments (annotator_id, sample_id);
