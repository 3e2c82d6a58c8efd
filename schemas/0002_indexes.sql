-- Schema version 2: indexes for the "latest per sample" queries and a view of the latest
-- pose per (sample, stage).

CREATE INDEX decisions_sample_target ON decisions (sample_id, target, id);
CREATE INDEX mask_versions_sample_kind ON mask_versions (sample_id, kind, version);
CREATE INDEX contact_parts_sample ON contact_parts (sample_id, id);
CREATE INDEX audit_log_sample ON audit_log (sample_id, id);
CREATE INDEX metrics_sample ON metrics (sample_id);
CREATE INDEX leases_expiry ON leases (expires_at_ms);

CREATE VIEW latest_poses AS
  SELECT p.* FROM object_poses p
  WHERE p.id = (SELECT max(q.id) FROM object_poses q
                WHERE q.sample_id = p.sample_id AND q.stage = p.stage);
