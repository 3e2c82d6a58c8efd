#!/usr/bin/env python3
"""Grows a schema-4 hoikit store to N samples by copying sample rows in SQL (for the start-up
figure at 25,000 samples only: the copies point at the same files, with their own names,
content hashes, object mesh version rows, poses and decisions). The apps read no file at
start-up, so this measures exactly what start-up costs at that size without 100 GB of data.

    python3 bench/scale/replicate_rows.py STORE N
"""
import sqlite3
import sys

store, target = sys.argv[1], int(sys.argv[2])
db = sqlite3.connect(store)
cur = db.cursor()
base = [r[0] for r in cur.execute("SELECT id FROM samples ORDER BY id")]
have = len(base)
k = 0
while have < target:
    src = base[k % len(base)]
    name, cat, sid, created = cur.execute("SELECT name, category, sample_id, created_at FROM samples WHERE id=?", (src,)).fetchone()
    new_sid = f"{sid}_copy{k:06d}"
    cur.execute("INSERT INTO samples(name, category, sample_id, created_at) VALUES (?,?,?,?)",
                (f"{cat}/{new_sid}", cat, new_sid, created))
    nid = cur.lastrowid
    cols = [r[1] for r in cur.execute("PRAGMA table_info(sample_assets)")][1:]
    vals = cur.execute(f"SELECT {','.join(cols)} FROM sample_assets WHERE sample_id=?", (src,)).fetchone()
    vals = list(vals)
    vals[cols.index("content_hash")] = f"{vals[cols.index('content_hash')]}:copy{k}"
    cur.execute(f"INSERT INTO sample_assets(sample_id,{','.join(cols)}) VALUES ({','.join('?' * (len(cols) + 1))})",
                [nid] + vals)
    for table in ("object_mesh_versions", "object_poses", "decisions"):
        tcols = [r[1] for r in cur.execute(f"PRAGMA table_info({table})") if r[1] not in ("id", "sample_id")]
        cur.execute(f"INSERT INTO {table}(sample_id,{','.join(tcols)}) SELECT ?,{','.join(tcols)} FROM {table} WHERE sample_id=?",
                    (nid, src))
    have += 1
    k += 1
db.commit()
print(f"{store}: {have} samples")
