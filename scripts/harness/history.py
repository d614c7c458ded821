"""Results history in SQLite: every finished job's metrics with revision, date and config."""
import json
import os
import sqlite3
import time

from . import util

SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  run_id TEXT NOT NULL,
  date TEXT NOT NULL,
  revision TEXT NOT NULL,
  preset TEXT,
  scene TEXT NOT NULL,
  planner TEXT NOT NULL,
  config TEXT NOT NULL,
  metrics TEXT NOT NULL,        -- JSON: the summary row
  UNIQUE(run_id, scene, planner, config)
);
CREATE INDEX IF NOT EXISTS jobs_key ON jobs(scene, planner, config, date);
"""

# Metrics compared night to night: (row key, lower is better).
TRACKED = [("views", True), ("path_m", True), ("err90", True), ("err95", True), ("avgd", True),
           ("completeness.0", False), ("completeness.1", False), ("completeness.2", False),
           ("time_s.plan", True), ("time_s.mvs", True)]


def db_path():
    return os.path.join(util.RESULTS, "history.sqlite")


def connect(path=None):
    path = path or db_path()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    con = sqlite3.connect(path)
    con.executescript(SCHEMA)
    return con


def record(rows, run_id, revision, preset, date=None, path=None):
    date = date or time.strftime("%Y-%m-%d")
    con = connect(path)
    with con:
        for r in rows:
            if r.get("status") not in ("done", "planned"):
                continue
            con.execute("INSERT OR REPLACE INTO jobs(run_id, date, revision, preset, scene, planner, config, metrics)"
                        " VALUES (?,?,?,?,?,?,?,?)",
                        (run_id, date, revision, preset, r["scene"], r["planner"], r["config"], json.dumps(r)))
    con.close()


def runs(path=None, prefix=""):
    """Distinct run ids with their dates, oldest first."""
    con = connect(path)
    out = con.execute("SELECT run_id, MIN(date) FROM jobs WHERE run_id LIKE ? GROUP BY run_id ORDER BY MIN(date), run_id",
                      (prefix + "%",)).fetchall()
    con.close()
    return out


def rows_of(run_id, path=None):
    con = connect(path)
    out = [json.loads(m) for (m,) in con.execute("SELECT metrics FROM jobs WHERE run_id = ?", (run_id,))]
    con.close()
    return out


def value(row, key):
    if "." in key:
        a, b = key.split(".", 1)
        v = row.get(a)
        if isinstance(v, list):
            return v[int(b)] if int(b) < len(v) else None
        if isinstance(v, dict):
            return v.get(b)
        return None
    return row.get(key)
